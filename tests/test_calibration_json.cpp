#include <gtest/gtest.h>

#include <utility>

#include "tcal/angle.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"

using namespace tcal;

namespace {
std::string error_of(const std::string& text) {
  try {
    parse_calibration(text, "c.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(CalibrationJson, FourKeyFileLoads) {
  const Calibration c = parse_calibration(
      R"({"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]]})",
      "c.json");
  EXPECT_EQ(c.kind, CalibrationKind::fine);
  EXPECT_TRUE(c.T_i_t.isIdentity());
  EXPECT_TRUE(c.mount.is_ideal());
}

TEST(CalibrationJson, RoundTripIsExact) {
  Calibration c;
  c.T_i_t = euler_to_matrix({0.0123, -0.0456, 0.0789});
  c.mount[MountTerm::CA] = deg_to_rad(0.05);
  c.extra["fit"] = {{"rms_deg", 0.01}};
  const Calibration back = parse_calibration(calibration_to_json(c), "r.json");
  EXPECT_EQ((back.T_i_t - c.T_i_t).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(back.mount[MountTerm::CA], c.mount[MountTerm::CA]);
  EXPECT_EQ(back.extra["fit"]["rms_deg"], 0.01);

  c.latency_s = 0.0123;
  c.latency_sigma_s = 0.0004;
  c.lever_arm_i_m = Eigen::Vector3d(0.5, -1.25, 2.0);
  c.lever_arm_sigma_m = Eigen::Vector3d(0.01, 0.02, 0.03);
  const Calibration lt = parse_calibration(calibration_to_json(c), "lt.json");
  EXPECT_EQ(lt.latency_s, 0.0123);
  EXPECT_EQ(lt.latency_sigma_s, 0.0004);
  EXPECT_EQ(lt.lever_arm_i_m, c.lever_arm_i_m);
  EXPECT_EQ(*lt.lever_arm_sigma_m, *c.lever_arm_sigma_m);
  EXPECT_FALSE(back.latency_sigma_s.has_value());
  EXPECT_TRUE(back.lever_arm_i_m.isZero());

  Calibration co;
  co.kind = CalibrationKind::coarse;
  co.delta_pitch_deg = 0.186;
  co.delta_roll_deg = -0.051;
  const Calibration cb = parse_calibration(calibration_to_json(co), "co.json");
  EXPECT_EQ(cb.kind, CalibrationKind::coarse);
  EXPECT_EQ(cb.delta_pitch_deg, 0.186);
  EXPECT_EQ(cb.delta_roll_deg, -0.051);
}

TEST(CalibrationJson, BadFilesAreRefusedWithLocation) {
  EXPECT_EQ(error_of("{\"format\": \"tcal-calibration\",\n \"version\": }"),
            "c.json:2:13: malformed JSON: syntax error while parsing value - unexpected '}'; "
            "expected '[', '{', or a literal");
  EXPECT_EQ(error_of(R"({"format":"other","version":1,"kind":"fine","T_i_t":[]})"),
            "c.json:1:2: 'format': expected \"tcal-calibration\"");
  EXPECT_EQ(
      error_of(
          "{\"format\":\"tcal-calibration\",\n\"version\":2,\"kind\":\"fine\",\"T_i_t\":[]}"),
      "c.json:2:1: 'version': unsupported version 2 (this tcal reads version 1)");
  EXPECT_EQ(error_of(R"({"format":"tcal-calibration","version":1,"kind":"odd","T_i_t":[]})"),
            "c.json:1:42: 'kind': expected \"fine\" or \"coarse\", got \"odd\"");
  // Files whose message is checked by a fragment: (body after "kind", fragment).
  const std::pair<const char*, const char*> cases[] = {
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1.000001]]})", "'T_i_t': not a rotation"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,-1]]})", "not a rotation"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,"x"]]})", "expected a number"},
      {R"("coarse","T_i_t":[[1,0,0],[0,1,0],[0,0,1]]})", "needs the object 'coarse'"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"mount":{"XX_deg":1}})", "unknown mount term"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"time":{"latency":1}})", "unknown key in 'time'"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"mount":{"CA_deg":89.9}})", "'CA_deg': 89.900000 is outside [-10, 10] degrees"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"mount":{"TF_deg":-1e6}})", "is outside [-10, 10]"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"time":{"latency_s":60}})", "over 10 s"},
      {R"("fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"lever_arm_i_m":[1,2]})", "expected 3 numbers"},
  };
  for (const auto& [body, fragment] : cases)
    EXPECT_NE(error_of(std::string(R"({"format":"tcal-calibration","version":1,"kind":)") + body)
                  .find(fragment),
              std::string::npos)
        << body;
  EXPECT_EQ(error_of("[1,2]"), "c.json:1:1: a calibration must be a JSON object");
}

TEST(CalibrationJson, NumberBeyondDoubleRangeIsInputError) {
  // Found by fuzz_calibration_json: nlohmann throws out_of_range, not parse_error.
  EXPECT_EQ(error_of("{\"format\":\"tcal-calibration\",\n\"version\": 1e999}"),
            "c.json:2:12: malformed JSON: number out of range");
}

TEST(CalibrationJson, EveryTermOfTheTableLoads) {
  const Calibration c = parse_calibration(
      R"({"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],)"
      R"("mount":{"HASA_deg":0.01,"TX_deg":-0.02,"HECE2_deg":10}})",
      "c.json");
  EXPECT_EQ(c.mount[MountTerm::HASA], deg_to_rad(0.01));
  EXPECT_EQ(c.mount[MountTerm::TX], deg_to_rad(-0.02));
  EXPECT_EQ(c.mount[MountTerm::HECE2], deg_to_rad(10.0));
  const Calibration back = parse_calibration(calibration_to_json(c), "r.json");
  EXPECT_EQ(back.mount.term_rad, c.mount.term_rad);
}
