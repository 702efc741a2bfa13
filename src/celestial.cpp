#include "tcal/celestial.hpp"

#include <erfa.h>
#include <erfam.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {
namespace {

constexpr double kMasToRad = kPi / (180.0 * 3600.0 * 1000.0);
constexpr double kMetresPerAu = ERFA_DAU;

// Built with append(): GCC 12 warns falsely (-Wrestrict) on operator+ chains.
std::string quoted(std::string_view s) {
  std::string q = "'";
  q.append(s).append("'");
  return q;
}

std::string shortest(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

void check_range(double v, double lo, double hi, const char* what) {
  if (!std::isfinite(v) || v < lo || v > hi)
    throw InputError(std::string(what) + " must be within [" + shortest(lo) + ", " + shortest(hi) +
                     "], got " + shortest(v));
}

void validate(const ObservingConditions& c) {
  validate_position(c.site, "observer position");
  check_range(c.dut1_s, -1.0, 1.0, "UT1 - UTC (dut1_s, seconds)");
  check_range(c.weather.pressure_hpa, 0.0, 2000.0, "pressure (hPa)");
  check_range(c.weather.temperature_c, -100.0, 80.0, "temperature (deg C)");
  check_range(c.weather.relative_humidity, 0.0, 1.0, "relative humidity (fraction 0-1)");
  check_range(c.wavelength_um, 0.1, 1e6, "wavelength (micrometres)");
  if (!std::isfinite(c.utc.jd1) || !std::isfinite(c.utc.jd2))
    throw InputError("time is not finite");
}

/// ERFA's star-independent parameters for the site and time: Earth
/// ephemeris, CIP/CIO, Earth rotation, refraction constants.
struct Context {
  eraASTROM astrom{};
  double tt1 = 0, tt2 = 0;  ///< TT, two-part JD
  bool dubious_year = false;
};

Context make_context(const ObservingConditions& c) {
  validate(c);
  Context ctx;
  double eo = 0;
  const int st = eraApco13(c.utc.jd1, c.utc.jd2, c.dut1_s, deg_to_rad(c.site.lon_deg),
                           deg_to_rad(c.site.lat_deg), c.site.h_m, 0.0, 0.0, c.weather.pressure_hpa,
                           c.weather.temperature_c, c.weather.relative_humidity, c.wavelength_um,
                           &ctx.astrom, &eo);
  if (st < 0) throw InputError("time outside what ERFA accepts (eraApco13: unacceptable date)");
  ctx.dubious_year = st == 1;
  double tai1 = 0, tai2 = 0;
  if (eraUtctai(c.utc.jd1, c.utc.jd2, &tai1, &tai2) < 0 ||
      eraTaitt(tai1, tai2, &ctx.tt1, &ctx.tt2) != 0)
    throw InputError("time outside what ERFA accepts (UTC to TT)");
  return ctx;
}

Eigen::Vector3d vec(const double v[3]) {
  return {v[0], v[1], v[2]};
}

/// BCRS position (au) of a body at TT = tt1 + tt2 − dt_days.
Eigen::Vector3d body_bcrs_au(Body b, double tt1, double tt2, double dt_days) {
  const double t2 = tt2 - dt_days;
  double pvh[2][3], pvb[2][3];
  if (eraEpv00(tt1, t2, pvh, pvb) < 0) throw InputError("time outside ERFA's Earth ephemeris");
  const Eigen::Vector3d earth = vec(pvb[0]);
  const Eigen::Vector3d sun = earth - vec(pvh[0]);
  switch (b) {
    case Body::sun:
      return sun;
    case Body::moon: {
      double pv[2][3];
      eraMoon98(tt1, t2, pv);  // geocentric, GCRS axes
      return earth + vec(pv[0]);
    }
    default: {
      const int np = b == Body::mercury ? 1
                     : b == Body::venus ? 2
                     : b == Body::mars
                         ? 4
                         : 5 + (static_cast<int>(b) - static_cast<int>(Body::jupiter));
      double pv[2][3];
      if (eraPlan94(tt1, t2, np, pv) < 0) throw InputError("ERFA's eraPlan94 refused the planet");
      // plan94 is referred to the mean equator and equinox of J2000 (the
      // dynamical frame of DE200); the frame bias (≈ 23 mas) takes it to ICRS:
      // v_J2000 = rb v_ICRS.
      double rb[3][3], rp[3][3], rbp[3][3];
      eraBp06(tt1, t2, rb, rp, rbp);
      Eigen::Matrix3d RB;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) RB(i, j) = rb[i][j];
      return sun + RB.transpose() * vec(pv[0]);
    }
  }
}

ObservedPlace observed_from_cirs(const Context& ctx, double ri, double di) {
  double aob = 0, zob = 0, hob = 0, dob = 0, rob = 0;
  eraASTROM astrom = ctx.astrom;
  eraAtioq(ri, di, &astrom, &aob, &zob, &hob, &dob, &rob);
  ObservedPlace out;
  out.az_deg = wrap_0_360_deg(rad_to_deg(aob));
  out.el_deg = 90.0 - rad_to_deg(zob);
  out.dubious_year = ctx.dubious_year;
  return out;
}

}  // namespace

UtcTime parse_utc(std::string_view text) {
  Iso8601Error e;
  const auto f = parse_iso8601(text, &e);
  if (!f) throw InputError(e.message(text));
  double sec = f->second, frac = 0.0, scale = 0.1;
  for (const char c : f->fraction) frac += (c - '0') * scale, scale /= 10;
  sec += frac;
  UtcTime t;
  // The fields are checked (a real date, second 60 only where ERFA has a
  // leap second): eraDtf2d can only warn of a "dubious year" (status 1).
  if (eraDtf2d("UTC", f->year, f->month, f->day, f->hour, f->minute, sec, &t.jd1, &t.jd2) >= 2 ||
      !std::isfinite(t.jd1))
    throw InputError(Iso8601Error{"past the end of the day", 0, false}.message(text));
  return t;
}

Weather standard_atmosphere(double h_m) {
  Weather w;
  const double base = 1.0 - 2.25577e-5 * h_m;
  w.pressure_hpa = base > 0.0 ? 1013.25 * std::pow(base, 5.25588) : 0.0;
  w.temperature_c = 15.0 - 0.0065 * h_m;
  w.relative_humidity = 0.5;
  // ERFA limits temperatures to [−150, 200] °C itself; keep validate() happy
  // above the tropopause, where the pressure is small anyway.
  w.temperature_c = std::clamp(w.temperature_c, -100.0, 80.0);
  return w;
}

Body parse_body(std::string_view name) {
  std::string n(name);
  while (!n.empty() && (n.back() == ' ' || n.back() == '\t')) n.pop_back();
  n.erase(0,
          n.find_first_not_of(" \t") == std::string::npos ? n.size() : n.find_first_not_of(" \t"));
  std::transform(n.begin(), n.end(), n.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  constexpr std::array<Body, 9> all{Body::sun,    Body::moon,   Body::mercury,
                                    Body::venus,  Body::mars,   Body::jupiter,
                                    Body::saturn, Body::uranus, Body::neptune};
  for (const Body b : all)
    if (n == to_string(b)) return b;
  throw InputError("unknown body " + quoted(name) +
                   " (known: sun, moon, mercury, venus, mars, jupiter, saturn, uranus, neptune)");
}

const char* to_string(Body b) {
  switch (b) {
    case Body::sun:
      return "sun";
    case Body::moon:
      return "moon";
    case Body::mercury:
      return "mercury";
    case Body::venus:
      return "venus";
    case Body::mars:
      return "mars";
    case Body::jupiter:
      return "jupiter";
    case Body::saturn:
      return "saturn";
    case Body::uranus:
      return "uranus";
    case Body::neptune:
      return "neptune";
  }
  return "?";
}

ObservedPlace observe_star(const Star& star, const ObservingConditions& c) {
  validate(c);
  check_range(star.ra_deg, -360.0, 720.0, "right ascension (deg)");
  check_range(star.dec_deg, -90.0, 90.0, "declination (deg)");
  check_range(star.pm_ra_cosdec_mas_yr, -1e5, 1e5, "proper motion in RA (mas/yr)");
  check_range(star.pm_dec_mas_yr, -1e5, 1e5, "proper motion in Dec (mas/yr)");
  check_range(star.parallax_mas, 0.0, 1000.0, "parallax (mas; 0 when unknown)");
  check_range(star.epoch_jyear, 1000.0, 3000.0, "epoch (Julian year)");
  double rc = deg_to_rad(star.ra_deg), dc = deg_to_rad(star.dec_deg);
  const double cosd = std::cos(dc);
  if (star.pm_ra_cosdec_mas_yr != 0.0 && cosd < 1e-9)
    throw InputError("a proper motion in RA is undefined at the celestial pole");
  // ERFA wants dα/dt, catalogues give μα cos δ.
  double pr = star.pm_ra_cosdec_mas_yr == 0.0 ? 0.0 : star.pm_ra_cosdec_mas_yr * kMasToRad / cosd;
  double pd = star.pm_dec_mas_yr * kMasToRad;
  double px = star.parallax_mas / 1000.0;  // arcsec
  double rv = 0.0;
  if (star.epoch_jyear != 2000.0) {
    // eraAtco13 takes a J2000.0 catalogue; carry the entry there along its
    // straight-line space motion (eraPmsafe handles zero parallax by a large
    // but finite distance, status 1, which is no error).
    double e1 = 0, e2 = 0;
    eraEpj2jd(star.epoch_jyear, &e1, &e2);
    double r2 = 0, d2 = 0, pr2 = 0, pd2 = 0, px2 = 0, rv2 = 0;
    const int st =
        eraPmsafe(rc, dc, pr, pd, px, rv, e1, e2, ERFA_DJ00, 0.0, &r2, &d2, &pr2, &pd2, &px2, &rv2);
    if (st < 0 || (st & 2))
      throw InputError("the star's space motion cannot be propagated (eraPmsafe status " +
                       std::to_string(st) + ")");
    rc = r2, dc = d2, pr = pr2, pd = pd2, rv = rv2;
    // A parallax that eraPmsafe made up for a star without one stays made up
    // (≤ 1e-7″ of parallactic shift); a real one is carried over.
    px = px2;
  }
  double aob = 0, zob = 0, hob = 0, dob = 0, rob = 0, eo = 0;
  const int st =
      eraAtco13(rc, dc, pr, pd, px, rv, c.utc.jd1, c.utc.jd2, c.dut1_s, deg_to_rad(c.site.lon_deg),
                deg_to_rad(c.site.lat_deg), c.site.h_m, 0.0, 0.0, c.weather.pressure_hpa,
                c.weather.temperature_c, c.weather.relative_humidity, c.wavelength_um, &aob, &zob,
                &hob, &dob, &rob, &eo);
  if (st < 0) throw InputError("time outside what ERFA accepts (eraAtco13: unacceptable date)");
  ObservedPlace out;
  out.az_deg = wrap_0_360_deg(rad_to_deg(aob));
  out.el_deg = 90.0 - rad_to_deg(zob);
  out.dubious_year = st == 1;
  return out;
}

ObservedPlace observe_body(Body body, const ObservingConditions& c) {
  const Context ctx = make_context(c);
  const eraASTROM& a = ctx.astrom;
  const Eigen::Vector3d observer = vec(a.eb);  // site, BCRS, au, at the observation
  // Light time: the body where it was when the light we see left it.
  double tau = 0.0;  // days
  Eigen::Vector3d pos = body_bcrs_au(body, ctx.tt1, ctx.tt2, 0.0);
  for (int it = 0; it < 20; ++it) {
    const double next = (pos - observer).norm() * ERFA_AULT / ERFA_DAYSEC;
    const bool done = std::abs(next - tau) < 1e-12;
    tau = next;
    pos = body_bcrs_au(body, ctx.tt1, ctx.tt2, tau);
    if (done) break;
  }
  const Eigen::Vector3d d = pos - observer;
  const double dist_au = d.norm();
  double p[3] = {d.x() / dist_au, d.y() / dist_au, d.z() / dist_au};
  if (body != Body::sun) {
    // Deflection by the Sun with the body's own heliocentric direction (a
    // star's would be p itself, eraLdsun); the limiter is eraLdsun's.
    const Eigen::Vector3d sun = observer - a.em * vec(a.eh);
    const Eigen::Vector3d qv = (pos - sun).normalized();
    double q[3] = {qv.x(), qv.y(), qv.z()};
    double e[3] = {a.eh[0], a.eh[1], a.eh[2]};
    const double em2 = std::max(a.em * a.em, 1.0);
    double p1[3];
    eraLd(1.0, p, q, e, a.em, 1e-6 / em2, p1);
    const double n = std::sqrt(p1[0] * p1[0] + p1[1] * p1[1] + p1[2] * p1[2]);
    for (int k = 0; k < 3; ++k) p[k] = p1[k] / n;
  }
  double v[3] = {a.v[0], a.v[1], a.v[2]};
  double ppr[3], pi[3];
  eraAb(p, v, a.em, a.bm1, ppr);
  double bpn[3][3];
  std::copy(&a.bpn[0][0], &a.bpn[0][0] + 9, &bpn[0][0]);
  eraRxp(bpn, ppr, pi);
  double ri = 0, di = 0;
  eraC2s(pi, &ri, &di);
  ObservedPlace out = observed_from_cirs(ctx, eraAnp(ri), di);
  out.distance_m = dist_au * kMetresPerAu;
  return out;
}

}  // namespace tcal
