// Sightings CSV: celestial, position and angle targets, the lever arm (sightings.hpp,
// SPEC 5.2, 5.3), the rate columns and attitude_at (SPEC 5.1).
#include <gtest/gtest.h>

#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/sightings.hpp"
#include "tcal/utc_time.hpp"

using namespace tcal;

namespace {
const std::string kHeader =
    "id,time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,"
    "vehicle_h_m,target_lat_deg,target_lon_deg,target_h_m,target_ra_deg,target_dec_deg,"
    "target_pm_ra_mas_yr,target_parallax_mas,target_epoch,target_body,pressure_hpa,"
    "temperature_c,relative_humidity,wavelength_um,dut1_s\n";

std::vector<Sighting> read(const std::string& text, SightingRequirements req = {false, true, 0}) {
  std::istringstream in(text);
  return read_sightings(in, "c.csv", req);
}
std::string error_of(const std::string& text, SightingRequirements req = {false, true, 0}) {
  try {
    read(text, req);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
ObservingConditions at(const char* time, GeodeticPosition site) {
  ObservingConditions c;
  c.utc = parse_utc(time);
  c.site = site;
  c.weather = standard_atmosphere(site.h_m);
  return c;
}
}  // namespace

TEST(Sightings, StarsBodiesPositionsAndAnglesShareAFile) {
  const auto s =
      read(kHeader +
           // a star with everything given
           "vega,2024-08-01T21:00:00Z,10,0,0,45,7,300,,,,279.23473479,38.78368896,200.94,130.23,"
           "2000,,950,12,0.4,1.5,0.3\n"
           // a star with no weather: the standard atmosphere at 300 m, 4 µm
           "vega0,2024-08-01T21:00:00Z,10,0,0,45,7,300,,,,279.23473479,38.78368896,,,,,,,,,\n"
           // pressure 0: no refraction
           "vega_geo,2024-08-01T21:00:00Z,10,0,0,45,7,300,,,,279.23473479,38.78368896,,,,,0,,,,\n"
           // a body
           "moon,2024-08-01T21:00:00Z,10,0,0,45,7,300,,,,,,,,,Moon,,,,,\n"
           // a surveyed target
           "mast,,10,0,0,45,7,300,45.01,7,350,,,,,,,,,,,\n");
  ASSERT_EQ(s.size(), 5u);
  const GeodeticPosition site{45, 7, 300};
  ObservingConditions c = at("2024-08-01T21:00:00Z", site);
  c.weather = {950, 12, 0.4};
  c.wavelength_um = 1.5;
  c.dut1_s = 0.3;
  Star vega{279.23473479, 38.78368896, 200.94, 0, 130.23, 2000};
  const ObservedPlace v = observe_star(vega, c);
  EXPECT_EQ(s[0].target_source, TargetSource::star);
  EXPECT_NEAR(s[0].target_n->az_deg, v.az_deg, 1e-12);
  EXPECT_NEAR(s[0].target_n->el_deg, v.el_deg, 1e-12);
  EXPECT_FALSE(s[0].range_m.has_value());
  vega = {279.23473479, 38.78368896};
  const ObservedPlace v0 = observe_star(vega, at("2024-08-01T21:00:00Z", site));
  EXPECT_NEAR(s[1].target_n->el_deg, v0.el_deg, 1e-12);
  ObservingConditions geo = at("2024-08-01T21:00:00Z", site);
  geo.weather.pressure_hpa = 0;
  const ObservedPlace vg = observe_star(vega, geo);
  EXPECT_NEAR(s[2].target_n->el_deg, vg.el_deg, 1e-12);
  EXPECT_GT(s[1].target_n->el_deg - s[2].target_n->el_deg, 5.0 / 3600);  // refraction at 82°
  EXPECT_EQ(s[3].target_source, TargetSource::body);
  EXPECT_NEAR(s[3].target_n->az_deg,
              observe_body(Body::moon, at("2024-08-01T21:00:00Z", site)).az_deg, 1e-12);
  EXPECT_EQ(s[4].target_source, TargetSource::positions);
  EXPECT_NEAR(*s[4].range_m, 1112.0, 2.0);
}

TEST(Sightings, WavelengthFromTheRequirementsUnlessACellGivesIt) {
  const std::string text = kHeader +
                           "a,2024-08-01T21:00:00Z,0,0,0,45,7,0,,,,279.2347,38.7837,,,,,,,,,\n"
                           "b,2024-08-01T21:00:00Z,0,0,0,45,7,0,,,,279.2347,38.7837,,,,,,,,0.5,\n";
  SightingRequirements req{false, true, 0};
  req.wavelength_um = 0.5;
  const auto s = read(text, req);
  EXPECT_NEAR(s[0].target_n->el_deg, s[1].target_n->el_deg, 1e-12);
  const auto d = read(text);  // default 4 µm: less refraction than at 0.5 µm
  EXPECT_LT(d[0].target_n->el_deg, d[1].target_n->el_deg - 0.05 / 3600);
}

TEST(Sightings, AngleColumnsComeFirst) {
  const auto s = read(
      "time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,"
      "vehicle_h_m,target_az_deg,target_el_deg,target_body\n"
      "2024-08-01T21:00:00Z,0,0,0,45,7,0,12,34,sun\n2024-08-01T21:00:00Z,0,0,0,45,7,0,,,sun\n");
  EXPECT_EQ(s[0].target_source, TargetSource::angles);
  EXPECT_EQ(s[0].target_n->az_deg, 12.0);
  EXPECT_EQ(s[1].target_source, TargetSource::body);
  EXPECT_LT(s[1].target_n->el_deg, 0.0);  // 23:00 local summer time: the Sun is down
}

TEST(Sightings, LeverArmIsAppliedToPositionTargets) {
  const std::string text =
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,"
      "target_lat_deg,target_lon_deg,target_h_m\n33,2,-3,45,7,100,45.003,7.002,110\n";
  SightingRequirements req{false, true, 0.13};
  req.lever_arm_i_m = {0.5, 1.8, 0.9};
  const auto s = read(text, req);
  const TargetAngles t = target_angles_from_centre({45, 7, 100}, {33, 2, -3}, {0.5, 1.8, 0.9},
                                                   {45.003, 7.002, 110}, 0.13);
  EXPECT_NEAR(s[0].target_n->az_deg, t.az_deg, 1e-12);
  EXPECT_NEAR(s[0].target_n->el_deg, t.el_deg, 1e-12);
  EXPECT_NEAR(*s[0].range_m, t.range_m, 1e-9);
  const auto plain = read(text, {false, true, 0.13});
  EXPECT_GT(std::abs(plain[0].target_n->az_deg - t.az_deg), 0.01);
}

TEST(Sightings, CelestialErrorsNameLineAndColumn) {
  const std::string veh =
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,"
      "vehicle_lon_deg,vehicle_h_m";
  EXPECT_EQ(error_of(veh + ",target_body\n0,0,0,45,7,0,sun\n"),
            "c.csv:1: celestial targets ('target_body') need column 'time_utc'");
  EXPECT_EQ(error_of("time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_ra_deg,"
                     "target_dec_deg\n2024-01-01T00:00Z,0,0,0,1,2\n"),
            "c.csv:1: celestial targets ('target_ra_deg') need the vehicle position columns "
            "'vehicle_lat_deg', 'vehicle_lon_deg', 'vehicle_h_m'");
  EXPECT_EQ(error_of(veh + ",time_utc,target_ra_deg\n0,0,0,45,7,0,2024-01-01T00:00Z,1\n"),
            "c.csv:1: missing column 'target_dec_deg'");
  EXPECT_EQ(
      error_of(veh +
               ",time_utc,target_body,target_epoch\n0,0,0,45,7,0,2024-01-01T00:00Z,sun,2000\n"),
      "c.csv:1: column 'target_epoch' needs 'target_ra_deg', 'target_dec_deg'");
  const std::string h = veh + ",time_utc,target_body,relative_humidity\n";
  EXPECT_EQ(error_of(h + "0,0,0,45,7,0,,sun,\n"),
            "c.csv:2:14: a celestial target needs 'time_utc'");
  EXPECT_EQ(error_of(h + "0,0,0,45,7,0,2024-01-01 25:00,sun,\n")
                .rfind("c.csv:2:14: time '2024-01-01 25:00': bad hour", 0),
            0u);
  EXPECT_EQ(error_of(h + "0,0,0,45,7,0,2024-01-01T01:00Z,pluto,\n")
                .rfind("c.csv:2:32: unknown body 'pluto'", 0),
            0u);
  EXPECT_EQ(error_of(h + "0,0,0,45,7,0,2024-01-01T01:00Z,sun,50\n"),
            "c.csv:2:36: column 'relative_humidity': 50.000000 is outside [0, 1]");
  EXPECT_EQ(error_of(h + "0,0,0,,,,2024-01-01T01:00Z,sun,\n"),
            "c.csv:2:7: a celestial target needs the vehicle position");
  EXPECT_EQ(error_of(veh + ",time_utc,target_ra_deg,target_dec_deg,target_body\n"
                           "0,0,0,45,7,0,2024-01-01T01:00Z,1,2,sun\n"),
            "c.csv:2:36: both a star (target_ra_deg) and a body are given");
  EXPECT_EQ(
      error_of(veh + ",time_utc,target_ra_deg,target_dec_deg\n0,0,0,45,7,0,2024-01-01T01:00Z,1,\n"),
      "c.csv:2:34: half of the target RA/Dec pair is empty");
  EXPECT_EQ(
      error_of(veh + ",time_utc,target_ra_deg,target_dec_deg\n0,0,0,45,7,0,2024-01-01T01:00Z,,\n"),
      "c.csv:2:32: the row gives no target");
}

TEST(Sightings, DubiousYearsAreCounted) {
  std::istringstream in(
      "time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,"
      "vehicle_h_m,target_body\n2024-01-01T00:00Z,0,0,0,45,7,0,moon\n2045-01-01T00:00Z,0,0,0,45,"
      "7,0,moon\n");
  CsvReader r(in, "d.csv");
  SightingParser p(r, {false, true, 0});
  CsvRow row;
  std::vector<Sighting> s;
  while (r.next(row)) s.push_back(p.parse(row));
  EXPECT_FALSE(s[0].time_dubious);
  EXPECT_TRUE(s[1].time_dubious);
  EXPECT_EQ(p.dubious_time_rows(), 1u);
  EXPECT_NE(dubious_time_warning(1).find("leap-second"), std::string::npos);
  EXPECT_TRUE(dubious_time_warning(0).empty());
}

// Both sides of a sighting row at once: the rates (SPEC 5.1) beside a star,
// and a lever-arm position target, in one file; celestial cells take the
// strict number syntax (tcal/number.hpp) like the others.
TEST(Sightings, RatesBesideCelestialAndLeverArmTargets) {
  const std::string text =
      "time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,"
      "ins_pitch_rate_deg_s,ins_roll_rate_deg_s,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,"
      "target_lat_deg,target_lon_deg,target_h_m,target_ra_deg,target_dec_deg\n"
      "2024-08-01T21:00:00Z,33,2,-3,5,-1,0.5,45,7,100,,,,279.23473479,38.78368896\n"
      "2024-08-01T21:00:00Z,33,2,-3,,,,45,7,100,45.003,7.002,110,,\n";
  SightingRequirements req{false, true, 0.0};
  req.lever_arm_i_m = {0.5, 1.8, 0.9};
  const auto s = read(text, req);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].target_source, TargetSource::star);
  ASSERT_TRUE(s[0].ins_rate_deg_s);
  EXPECT_EQ(*s[0].ins_rate_deg_s, Eigen::Vector3d(5, -1, 0.5));
  EXPECT_DOUBLE_EQ(attitude_at(s[0], 0.1).heading_deg, 33.5);
  const ObservedPlace v =
      observe_star({279.23473479, 38.78368896}, at("2024-08-01T21:00:00Z", {45, 7, 100}));
  EXPECT_NEAR(s[0].target_n->el_deg, v.el_deg, 1e-12);
  EXPECT_EQ(s[1].target_source, TargetSource::positions);
  EXPECT_FALSE(s[1].ins_rate_deg_s);
  const TargetAngles t =
      target_angles_from_centre({45, 7, 100}, {33, 2, -3}, {0.5, 1.8, 0.9}, {45.003, 7.002, 110});
  EXPECT_NEAR(s[1].target_n->az_deg, t.az_deg, 1e-12);
  const std::string h =
      "time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,"
      "vehicle_h_m,target_ra_deg,target_dec_deg,pressure_hpa\n";
  EXPECT_EQ(error_of(h + "2024-08-01T21:00:00Z,0,0,0,45,7,0,0x10,38,\n"),
            "c.csv:2:35: column 'target_ra_deg': '0x10' is not a number");
  EXPECT_EQ(error_of(h + "2024-08-01T21:00:00Z,0,0,0,45,7,0,279,38,nan\n"),
            "c.csv:2:42: column 'pressure_hpa': 'nan' is not finite");
  EXPECT_EQ(error_of(h + "2024-08-01T21:00:00Z,0,0,0,45,7,-7e6,279,38,\n"),
            "c.csv:2:33: column 'vehicle_h_m': -7000000.000000 is outside [-12000, 10000000]");
}

namespace tcal {
namespace {

TEST(Sightings, RatesAndLatency) {
  std::istringstream in(
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,ins_pitch_rate_deg_s,"
      "ins_roll_rate_deg_s\n10,1,2,10,-0.5,0.25\n10,1,2,,,\n");
  const auto s = read_sightings(in, "s.csv", {});
  ASSERT_EQ(s.size(), 2u);
  ASSERT_TRUE(s[0].ins_rate_deg_s);
  EXPECT_FALSE(s[1].ins_rate_deg_s);
  const Attitude a = attitude_at(s[0], 0.02);
  EXPECT_DOUBLE_EQ(a.heading_deg, 10.2);
  EXPECT_DOUBLE_EQ(a.pitch_deg, 0.99);
  EXPECT_DOUBLE_EQ(a.roll_deg, 2.005);
  EXPECT_DOUBLE_EQ(attitude_at(s[1], 0.02).heading_deg, 10.0);
  std::istringstream two(
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,"
      "ins_pitch_rate_deg_s\n1,2,3,4,5\n");
  EXPECT_THROW((void)read_sightings(two, "t.csv", {}), InputError);
  std::istringstream half(
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,"
      "ins_pitch_rate_deg_s,ins_roll_rate_deg_s\n1,2,3,4,,6\n");
  EXPECT_THROW((void)read_sightings(half, "h.csv", {}), InputError);
}

}  // namespace
}  // namespace tcal

TEST(Sightings, AVehicleFixWithoutHeightServesAngleTargetsOnly) {
  // `tcal sightings` leaves vehicle_h_m empty where the INS log's GGA had
  // no altitude or geoid separation (issue 26).
  const std::string head =
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,"
      "target_az_deg,target_el_deg,target_lat_deg,target_lon_deg,target_h_m\n";
  const auto s = read(head + "33,2,-3,45,7,,120,1,,,\n");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_FALSE(s[0].vehicle_position);
  EXPECT_EQ(s[0].target_n->az_deg, 120.0);
  EXPECT_EQ(error_of(head + "33,2,-3,45,7,,,,45.003,7.002,110\n"),
            "c.csv:2:14: the vehicle height is empty (the INS log's fix had no altitude or geoid "
            "separation): a target given by position or a celestial target needs it");
  EXPECT_EQ(
      error_of(head + "33,2,-3,95,7,,120,1,,,\n").rfind("c.csv:2:9: column 'vehicle_lat_deg'", 0),
      0u);
  // Half a position is still an error.
  EXPECT_EQ(error_of(head + "33,2,-3,45,,,120,1,,,\n"),
            "c.csv:2:12: the vehicle position is incomplete");
}

// The sightings' time column is read by the one grammar of utc_time.hpp for
// both its uses (the row's instant and the celestial target's quasi-JD): an
// hh:mm time is exact on the integer scale (it came from the quasi-JD, to
// ≈40 µs), and a refusal names what, where in the text and where in the file.
TEST(Sightings, TimeColumnIsTheOneGrammar) {
  const std::string h =
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,"
      "time_utc,target_body\n";
  const auto s =
      read(h + "0,0,0,45,7,0,2024-01-01T01:00,sun\n0,0,0,45,7,0,2024-01-01t01:00:00-00:00,sun\n");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].time_utc_ns, parse_iso8601_utc("2024-01-01T01:00:00Z"));
  EXPECT_EQ(s[1].time_utc_ns, s[0].time_utc_ns);
  EXPECT_EQ(s[1].target_n->az_deg, s[0].target_n->az_deg);
  EXPECT_EQ(error_of(h + "0,0,0,45,7,0,2024-01-01T01:00+01:00,sun\n"),
            "c.csv:2:14: time '2024-01-01T01:00+01:00': offset +01:00 is not UTC (the time "
            "columns are UTC by contract: give the time in UTC) at character 17 (expected ISO "
            "8601 UTC, e.g. 2026-03-01T21:30:05.25Z)");
  EXPECT_EQ(error_of(h + "0,0,0,45,7,0,2024-01-01T01:00:00.5,sun\n"), "");
  EXPECT_EQ(error_of(h + "0,0,0,45,7,0,2024-01-01T01:00.5,sun\n")
                .rfind("c.csv:2:14: time '2024-01-01T01:00.5': unexpected '.5' after the time", 0),
            0u);
}

// Issue 28: a misspelt optional column was ignored, and its default taken
// silently (pressure_hPa moved IE by 1.8σ). A column that looks like one
// the file lacks is refused at its header cell; other extra columns, and
// look-alikes of columns that are there, are left alone.
TEST(Sightings, AColumnThatLooksLikeAMissingOneIsRefused) {
  const std::string att = "ins_heading_deg,ins_pitch_deg,ins_roll_deg,target_az_deg,target_el_deg";
  const std::string row = "0,0,0,10,5";
  const std::string after = "c.csv:1:" + std::to_string(att.size() + 2) + ": ";  // the next cell
  EXPECT_EQ(error_of(att + ",pressure_hPa\n" + row + ",900\n"),
            after + "column 'pressure_hPa' is not a sightings column: did you mean "
            "'pressure_hpa'? (rename it; a column tcal does not read must not look like one it "
            "does)");
  EXPECT_NE(error_of(att + ",dut1\n" + row + ",0.1\n").find(after + "column 'dut1' is not a sightings column: did you mean 'dut1_s'?"),
            std::string::npos);
  EXPECT_NE(error_of("target_pmra_mas_yr," + att + "\n1," + row + "\n")
                .find("c.csv:1:1: column 'target_pmra_mas_yr' is not a sightings column: did you "
                      "mean 'target_pm_ra_mas_yr'?"),
            std::string::npos);
  EXPECT_NE(error_of(att + ",ins_rol_rate_deg_s\n" + row + ",1\n").find("'ins_roll_rate_deg_s'"),
            std::string::npos);
  // Left alone: unrelated columns, a name that begins several ("target"),
  // and a look-alike of a column the file has.
  EXPECT_EQ(error_of(att + ",target,locked,tracker_x_deg,note\n" + row + ",t1,1,0.1,ok\n"), "");
  EXPECT_EQ(error_of(att + ",raw_target_az_deg\n" + row + ",10.1\n"), "");
  EXPECT_EQ(error_of(att + ",pressure_hpa,pressure_hPa\n0,0,0,10,5,900,900\n").find("pressure_hPa"),
            std::string::npos);
}
