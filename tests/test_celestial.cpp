#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/celestial.hpp"
#include "tcal/error.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {

constexpr const char* kPython = "/usr/bin/python3";

/// Why astropy cannot be used here, or empty when it can.
std::string astropy_missing() {
  if (!std::filesystem::exists(kPython)) return std::string(kPython) + " is absent";
  const std::string cmd = std::string(kPython) + " -c 'import astropy.coordinates' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) return "astropy is not installed (Debian python3-astropy)";
  return {};
}

struct Case {
  std::string line;  ///< input of tests/astropy_reference.py
  AzElDeg ours;
  double elevation_deg = 0;
};

/// Runs the reference script on all cases at once (astropy starts slowly).
std::vector<AzElDeg> astropy_azel(const std::vector<Case>& cases) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string in = (dir / ("tcal_astropy_in_" + std::to_string(::getpid()))).string();
  {
    std::ofstream f(in);
    for (const auto& c : cases) f << c.line << '\n';
  }
  const std::string cmd = std::string(kPython) + " " + TCAL_ASTROPY_REFERENCE + " < " + in;
  FILE* p = popen(cmd.c_str(), "r");
  std::vector<AzElDeg> out;
  if (!p) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) {
    AzElDeg a{NAN, NAN};
    if (std::sscanf(buf, "%lf %lf", &a.az_deg, &a.el_deg) != 2) ADD_FAILURE() << "astropy: " << buf;
    out.push_back(a);
  }
  pclose(p);
  std::filesystem::remove(in);
  return out;
}

double separation_arcsec(const AzElDeg& a, const AzElDeg& b) {
  return angle_between_deg(direction_from_azel(a), direction_from_azel(b)) * 3600.0;
}

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.10f", v);
  return b;
}

/// A time in 2000–2026 (inside ERFA's trusted leap-second years).
std::string random_time(std::mt19937_64& rng) {
  char b[64];
  const int y = static_cast<int>(test::uniform(rng, 2000, 2026.999));
  const int mo = 1 + static_cast<int>(test::uniform(rng, 0, 11.999));
  const int d = 1 + static_cast<int>(test::uniform(rng, 0, 27.999));
  const int h = static_cast<int>(test::uniform(rng, 0, 23.999));
  const int mi = static_cast<int>(test::uniform(rng, 0, 59.999));
  const double s = test::uniform(rng, 0, 59.999);
  std::snprintf(b, sizeof b, "%04d-%02d-%02dT%02d:%02d:%06.3fZ", y, mo, d, h, mi, s);
  return b;
}

ObservingConditions random_conditions(std::mt19937_64& rng, bool refraction, std::string& time) {
  ObservingConditions c;
  time = random_time(rng);
  c.utc = parse_utc(time);
  c.dut1_s = test::uniform(rng, -0.9, 0.9);
  c.site = {test::uniform(rng, -70, 70), test::uniform(rng, -180, 180),
            test::uniform(rng, -50, 3500)};
  if (refraction) {
    c.weather = {test::uniform(rng, 650, 1040), test::uniform(rng, -25, 35),
                 test::uniform(rng, 0, 1)};
    c.wavelength_um = std::uniform_int_distribution<int>(0, 1)(rng) ? 4.0 : 0.65;
  }
  return c;
}

std::string conditions_csv(const std::string& time, const ObservingConditions& c) {
  return time + "," + fmt(c.site.lat_deg) + "," + fmt(c.site.lon_deg) + "," + fmt(c.site.h_m) +
         "," + fmt(c.dut1_s) + "," + fmt(c.weather.pressure_hpa) + "," +
         fmt(c.weather.temperature_c) + "," + fmt(c.weather.relative_humidity) + "," +
         fmt(c.wavelength_um);
}

Case star_case(const Star& s, const ObservingConditions& c, const std::string& time) {
  Case k;
  const ObservedPlace o = observe_star(s, c);
  k.ours = o.azel();
  k.elevation_deg = o.el_deg;
  k.line = "star," + conditions_csv(time, c) + "," + fmt(s.ra_deg) + "," + fmt(s.dec_deg) + "," +
           fmt(s.pm_ra_cosdec_mas_yr) + "," + fmt(s.pm_dec_mas_yr) + "," + fmt(s.parallax_mas) +
           "," + fmt(s.epoch_jyear);
  return k;
}

Case body_case(Body b, const ObservingConditions& c, const std::string& time) {
  Case k;
  const ObservedPlace o = observe_body(b, c);
  k.ours = o.azel();
  k.elevation_deg = o.el_deg;
  k.line = "body," + conditions_csv(time, c) + "," + to_string(b);
  return k;
}

Star random_star(std::mt19937_64& rng) {
  Star s;
  s.ra_deg = test::uniform(rng, 0, 360);
  s.dec_deg = rad_to_deg(std::asin(test::uniform(rng, -1, 1)));
  s.pm_ra_cosdec_mas_yr = test::uniform(rng, -3000, 3000);
  s.pm_dec_mas_yr = test::uniform(rng, -3000, 3000);
  s.parallax_mas = std::uniform_int_distribution<int>(0, 1)(rng) ? test::uniform(rng, 1, 800) : 0;
  const double epochs[] = {2000.0, 2016.0, 1991.25};
  s.epoch_jyear = epochs[std::uniform_int_distribution<int>(0, 2)(rng)];
  return s;
}

/// The worst separation over the cases whose elevation is above `min_el`.
struct Agreement {
  double max_arcsec = 0, rms_arcsec = 0;
  int n = 0;
};
Agreement compare(const std::vector<Case>& cases, double min_el_deg) {
  const auto ref = astropy_azel(cases);
  EXPECT_EQ(ref.size(), cases.size());
  Agreement a;
  double sum2 = 0;
  for (std::size_t k = 0; k < cases.size() && k < ref.size(); ++k) {
    if (cases[k].elevation_deg < min_el_deg) continue;
    const double d = separation_arcsec(cases[k].ours, ref[k]);
    EXPECT_TRUE(std::isfinite(d)) << cases[k].line;
    if (std::getenv("TCAL_DEBUG_ASTROPY")) std::printf("%.4f %s\n", d, cases[k].line.c_str());
    a.max_arcsec = std::max(a.max_arcsec, d);
    sum2 += d * d;
    ++a.n;
  }
  a.rms_arcsec = a.n ? std::sqrt(sum2 / a.n) : 0;
  return a;
}

void report(const char* what, const Agreement& a) {
  std::printf("[ astropy  ] %s: %d cases, max %.2e\", RMS %.2e\"\n", what, a.n, a.max_arcsec,
              a.rms_arcsec);
  ::testing::Test::RecordProperty(std::string(what) + "_max_arcsec", std::to_string(a.max_arcsec));
}

}  // namespace

// --- independent reference: astropy's AltAz -------------------------------

TEST(Celestial, StarsAgreeWithAstropy) {
  // Stars without a parallax but with a large proper motion differ by up to
  // 0.005″ over 25 years: astropy's apply_space_motion gives them eraPmsafe's
  // made-up distance (a speed of ≈ 0.1 c, whose light-time terms shift them),
  // tcal propagates them as eraAtco13 does (linear, no distance).
  if (const auto why = astropy_missing(); !why.empty()) GTEST_SKIP() << why;
  std::mt19937_64 rng(test::kSeed + 1301);
  std::vector<Case> geo[2], refr[2];  // [0]: no parallax, [1]: with parallax
  std::string time;
  for (int k = 0; k < 120; ++k) {
    const Star s = random_star(rng);
    geo[s.parallax_mas > 0].push_back(star_case(s, random_conditions(rng, false, time), time));
  }
  for (int k = 0; k < 200; ++k) {
    const Star s = random_star(rng);
    refr[s.parallax_mas > 0].push_back(star_case(s, random_conditions(rng, true, time), time));
  }
  // Stars with the largest space motions and parallaxes (Hipparcos values).
  const Star famous[] = {
      {269.45207511, 4.69339088, -798.58, 10328.12, 548.31, 1991.25},   // Barnard's star
      {101.28715533, -16.71611586, -546.01, -1223.07, 379.21, 2000.0},  // Sirius
      {316.72474900, 38.74941400, 4164.0, 3249.0, 286.0, 2000.0},       // 61 Cygni A
      {37.95456067, 89.26410897, 44.48, -11.85, 7.54, 2000.0},          // Polaris
  };
  for (const Star& s : famous)
    for (int k = 0; k < 10; ++k)
      geo[1].push_back(star_case(s, random_conditions(rng, false, time), time));
  const Agreement g0 = compare(geo[0], -90.0), g1 = compare(geo[1], -90.0);
  const Agreement r0 = compare(refr[0], 15.0), r1 = compare(refr[1], 15.0);
  report("stars with parallax, no refraction, all elevations", g1);
  report("stars with parallax, refraction, elevation > 15 deg", r1);
  report("stars without parallax, no refraction, all elevations", g0);
  report("stars without parallax, refraction, elevation > 15 deg", r0);
  EXPECT_GT(g0.n + g1.n, 150);
  EXPECT_GT(r0.n + r1.n, 40);
  EXPECT_LT(g1.max_arcsec, 0.002);
  EXPECT_LT(r1.max_arcsec, 0.002);
  EXPECT_LT(g0.max_arcsec, 0.01);
  EXPECT_LT(r0.max_arcsec, 0.01);
}

TEST(Celestial, BodiesAgreeWithAstropy) {
  // astropy's 'builtin' ephemeris is ERFA's epv00/moon98/plan94 too, so what
  // is compared is the chain: light time, parallax, deflection, aberration,
  // Earth rotation, refraction. Two documented differences remain: the
  // reference script applies tcal's frame bias to plan94 (astropy omits it:
  // up to 0.06″ for Venus without), and astropy deflects the Sun's own light
  // by the Sun along an ill-defined Sun-to-source direction (≤ 0.02″; tcal
  // does not deflect the Sun).
  if (const auto why = astropy_missing(); !why.empty()) GTEST_SKIP() << why;
  std::mt19937_64 rng(test::kSeed + 1302);
  const Body bodies[] = {Body::moon,    Body::mercury, Body::venus,  Body::mars,
                         Body::jupiter, Body::saturn,  Body::uranus, Body::neptune};
  std::vector<Case> geo, refr, sun;
  std::string time;
  for (const Body b : bodies)
    for (int k = 0; k < 12; ++k) {
      geo.push_back(body_case(b, random_conditions(rng, false, time), time));
      refr.push_back(body_case(b, random_conditions(rng, true, time), time));
    }
  for (int k = 0; k < 24; ++k)
    sun.push_back(body_case(Body::sun, random_conditions(rng, k % 2 == 1, time), time));
  const Agreement g = compare(geo, -90.0);
  const Agreement r = compare(refr, 15.0);
  const Agreement s = compare(sun, 15.0);
  report("moon and planets, no refraction, all elevations", g);
  report("moon and planets, refraction, elevation > 15 deg", r);
  report("sun, with and without refraction, elevation > 15 deg", s);
  EXPECT_GT(r.n, 20);
  EXPECT_GT(s.n, 4);
  EXPECT_LT(g.max_arcsec, 0.002);
  EXPECT_LT(r.max_arcsec, 0.002);
  EXPECT_LT(s.max_arcsec, 0.03);
}

// --- properties with closed-form or almanac checks -------------------------

TEST(Celestial, ParseUtc) {
  const UtcTime j2000 = parse_utc("2000-01-01T12:00:00");
  EXPECT_DOUBLE_EQ(j2000.jd1 + j2000.jd2, 2451545.0);
  const UtcTime a = parse_utc(" 2024-03-01 21:30:05.25Z ");
  EXPECT_NEAR((a.jd1 - 2460370.5) * 86400.0 + a.jd2 * 86400.0, 21 * 3600 + 30 * 60 + 5.25, 1e-5);
  EXPECT_NO_THROW(parse_utc("2024-03-01T21:30+00:00"));
  EXPECT_NO_THROW(parse_utc("2016-12-31T23:59:60.5Z"));  // a leap second
  for (const char* bad :
       {"", "2024-03-01", "2024-13-01T00:00:00", "2024-02-30T00:00:00", "2024-03-01T24:00:00",
        "2024-03-01T12:60:00", "2017-06-30T23:59:60", "2024-03-01T21:30:05+01:00",
        "2024-03-01T21:30:05.", "24-03-01T21:30:05", "2024-03-01T21:30:05junk", "yesterday"})
    EXPECT_THROW(parse_utc(bad), InputError) << bad;
}

TEST(Celestial, ParseBody) {
  EXPECT_EQ(parse_body("Sun"), Body::sun);
  EXPECT_EQ(parse_body(" MOON "), Body::moon);
  EXPECT_EQ(parse_body("neptune"), Body::neptune);
  EXPECT_THROW(parse_body("pluto"), InputError);
  EXPECT_THROW(parse_body("earth"), InputError);
  EXPECT_THROW(parse_body(""), InputError);
}

TEST(Celestial, StandardAtmosphere) {
  const Weather w0 = standard_atmosphere(0.0);
  EXPECT_DOUBLE_EQ(w0.pressure_hpa, 1013.25);
  EXPECT_DOUBLE_EQ(w0.temperature_c, 15.0);
  EXPECT_DOUBLE_EQ(w0.relative_humidity, 0.5);
  const Weather w1 = standard_atmosphere(1000.0);  // ISA table: 898.76 hPa, 8.5 °C
  EXPECT_NEAR(w1.pressure_hpa, 898.76, 0.02);
  EXPECT_DOUBLE_EQ(w1.temperature_c, 8.5);
  // The ISA table's 540.48 hPa is for the geopotential height; the rounded
  // constants of the formula give 540.20.
  EXPECT_NEAR(standard_atmosphere(5000.0).pressure_hpa, 540.48, 0.3);
}

TEST(Celestial, SunAtNoonOnTheEquinox) {
  // 2024-03-20, Greenwich meridian: the Sun crosses it at ≈ 12:07:30 UTC
  // (equation of time −7.5 min) with declination ≈ 0: az 180°, el 90° − φ.
  ObservingConditions c;
  c.utc = parse_utc("2024-03-20T12:07:30Z");
  c.site = {45.0, 0.0, 0.0};
  const ObservedPlace sun = observe_body(Body::sun, c);
  EXPECT_NEAR(sun.az_deg, 180.0, 0.3);
  EXPECT_NEAR(sun.el_deg, 45.0, 0.2);
  ASSERT_TRUE(sun.distance_m.has_value());
  EXPECT_NEAR(*sun.distance_m / 1.495978707e11, 0.996, 0.002);  // March: just under 1 au
  // Six hours later it is near the western horizon.
  c.utc = parse_utc("2024-03-20T18:07:30Z");
  const ObservedPlace evening = observe_body(Body::sun, c);
  EXPECT_NEAR(evening.az_deg, 270.0, 3.0);
  EXPECT_NEAR(evening.el_deg, 0.0, 1.5);
}

TEST(Celestial, PolarisStandsAtTheLatitude) {
  ObservingConditions c;
  c.utc = parse_utc("2025-11-05T03:00:00Z");
  c.site = {52.0, 13.4, 40.0};
  const ObservedPlace p = observe_star({37.95456067, 89.26410897, 44.48, -11.85, 7.54}, c);
  EXPECT_NEAR(p.el_deg, 52.0, 0.8);  // Polaris is 0.7° from the pole
  EXPECT_NEAR(wrap_pm180_deg(p.az_deg), 0.0, 1.3);
}

TEST(Celestial, RefractionRaisesByAboutAnArcminuteAt45Degrees) {
  // The textbook constant: R ≈ 16.27″ · p[hPa] / T[K] · tan z for visible
  // light in dry air (58.0″ at z = 45°, 1010 hPa, 10 °C; the tan³ z term is
  // −0.07″ there). In the IR (4 µm) the refractivity of air is 1.7 % lower
  // (Cauchy: (n − 1)·1e6 ≈ 287.6 + 1.63/λ² + 0.0136/λ⁴ at STP).
  ObservingConditions c;
  c.site = {30.0, 0.0, 0.0};
  const Star s{0.0, 0.0};
  for (int m = 0; m < 24 * 60; m += 2) {
    c.utc = parse_utc("2024-06-01T" + std::string(m / 60 < 10 ? "0" : "") + std::to_string(m / 60) +
                      ":" + (m % 60 < 10 ? "0" : "") + std::to_string(m % 60) + ":00Z");
    if (std::abs(observe_star(s, c).el_deg - 45.0) < 0.3) break;
  }
  const double geometric = observe_star(s, c).el_deg;
  ASSERT_NEAR(geometric, 45.0, 0.3);
  c.weather = {1010.0, 10.0, 0.0};
  c.wavelength_um = 0.574;
  const double visible = observe_star(s, c).el_deg - geometric;
  const double textbook = 16.27 * 1010.0 / 283.15 * std::tan(deg_to_rad(90.0 - geometric));
  EXPECT_NEAR(visible * 3600, textbook, 0.7);
  c.wavelength_um = 4.0;
  const double ir = observe_star(s, c).el_deg - geometric;
  EXPECT_NEAR(ir / visible, 0.983, 0.003);
  c.wavelength_um = kDefaultWavelengthUm;
  c.weather = standard_atmosphere(0.0);
  EXPECT_GT(observe_star(s, c).el_deg - geometric, 50.0 / 3600);
}

TEST(Celestial, DubiousYearIsAWarning) {
  ObservingConditions c;
  c.site = {10, 20, 30};
  c.utc = parse_utc("2024-01-01T00:00:00Z");
  EXPECT_FALSE(observe_body(Body::moon, c).dubious_year);
  c.utc = parse_utc("2040-01-01T00:00:00Z");
  ObservedPlace p;
  EXPECT_NO_THROW(p = observe_body(Body::moon, c));
  EXPECT_TRUE(p.dubious_year);
  EXPECT_TRUE(observe_star({10, 20}, c).dubious_year);
}

TEST(Celestial, BadInputThrows) {
  ObservingConditions c;
  c.utc = parse_utc("2024-01-01T00:00:00Z");
  c.site = {10, 20, 30};
  EXPECT_THROW(observe_star({10, 91}, c), InputError);
  EXPECT_THROW(observe_star({10, 20, 0, 0, -1}, c), InputError);
  EXPECT_THROW(observe_star({10, 20, 0, 0, 0, 5000}, c), InputError);
  EXPECT_THROW(observe_star({10, 90, 5, 0}, c), InputError);  // μα at the pole
  ObservingConditions w = c;
  w.weather = {1000, 10, 50};  // humidity in percent
  EXPECT_THROW(observe_star({10, 20}, w), InputError);
  w = c;
  w.dut1_s = 3;
  EXPECT_THROW(observe_body(Body::sun, w), InputError);
  w = c;
  w.site.lat_deg = 95;
  EXPECT_THROW(observe_body(Body::sun, w), InputError);
}

TEST(Celestial, MatchesTheErfaTestCaseOfAtco13) {
  // t_erfa_c.c's eraAtco13 case (also in pyerfa's test_ufunc.py): aob =
  // 0.09251774485485515207 rad, zob = 1.407661405256499357 rad. Its RA
  // proper motion is dα/dt = 1e-5 rad/yr (μα cos δ = that × cos δ), its
  // radial velocity 55 km/s (≈ 6 mas here) and polar motion xp, yp = 0.05″,
  // 0.38″, both of which tcal sets to 0: the residual is dominated by them.
  Star s;
  s.ra_deg = rad_to_deg(2.71);
  s.dec_deg = rad_to_deg(0.174);
  s.pm_ra_cosdec_mas_yr = 1e-5 * std::cos(0.174) / deg_to_rad(kArcsecDeg / 1000.0);
  s.pm_dec_mas_yr = 5e-6 / deg_to_rad(kArcsecDeg / 1000.0);
  s.parallax_mas = 100.0;
  ObservingConditions c;
  c.utc = {2456384.5, 0.969254051};
  c.dut1_s = 0.1550675;
  c.site = {rad_to_deg(-1.2345856), rad_to_deg(-0.527800806), 2738.0};
  c.weather = {731.0, 12.8, 0.59};
  c.wavelength_um = 0.55;
  const ObservedPlace o = observe_star(s, c);
  const AzElDeg erfa{rad_to_deg(0.09251774485485515207), 90.0 - rad_to_deg(1.407661405256499357)};
  const double d = separation_arcsec(o.azel(), erfa);
  std::printf("[ erfa doc ] atco13 example: %.3f\" (polar motion 0 vs 0.38\")\n", d);
  // eraAtco13 itself with xp = yp = 0 and rv = 0 is 0.21248″ from the
  // documented result (pyerfa), so tcal's unit and time conversions add < 1 mas.
  EXPECT_NEAR(d, 0.21248, 0.001);
  // The same instant from its ISO 8601 form.
  const UtcTime iso = parse_utc("2013-04-02T23:15:43.55Z");
  EXPECT_NEAR((iso.jd1 - c.utc.jd1 + iso.jd2 - c.utc.jd2) * 86400.0, 0.0, 1e-3);
}
