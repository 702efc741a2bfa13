// fine_setup() (fine_request.hpp): the one check of `tcal fine`'s options,
// which the command line and Python share, and the words it shares with the
// configuration's reader.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tcal/error.hpp"
#include "tcal/fine_request.hpp"
#include "tcal/noise_model.hpp"

using namespace tcal;

namespace {

/// The message fine_setup() refuses `r` with, under `face`.
std::string refusal(const FineRequest& r, OptionFace face) {
  try {
    fine_setup(r, face);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

std::string config_refusal(const std::string& json) {
  try {
    noise_model_from_json(nlohmann::json::parse(json), "c.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace

TEST(FineRequest, OptionNamesAsEachFaceSpellsThem) {
  EXPECT_EQ(option_name("sigma_heading", OptionFace::flag), "--sigma-heading");
  EXPECT_EQ(option_name("sigma_heading", OptionFace::keyword), "sigma_heading");
  EXPECT_EQ(option_name("latency", OptionFace::flag), "--latency");
}

TEST(FineRequest, RangesSayWhatIsWrongInOneWay) {
  EXPECT_EQ(range_problem(-1, {0, 90}), "-1 is outside [0, 90]");
  EXPECT_EQ(range_problem(0, {0, 90, true}), "0 is outside (0, 90]");
  EXPECT_EQ(range_problem(0, {0, 90}), "");
  EXPECT_EQ(range_problem(90, {0, 90}), "");
  EXPECT_EQ(range_problem(NAN, {0, 90}), "nan is not finite");
  EXPECT_EQ(range_problem(INFINITY, {0, 90}), "inf is not finite");
  EXPECT_THROW(checked_in(91, {0, 90}, "x"), InputError);
  EXPECT_EQ(checked_in(45, {0, 90}, "x"), 45);
}

// The same bad value through the flags, the keywords and a configuration's
// noise block: one message, the option named as each face names it.
TEST(FineRequest, ABadValueGetsOneMessageThroughEveryFace) {
  struct Case {
    std::optional<double> FineRequest::*member;
    const char* key;
    const char* field;
    double bad;
    const char* body;
  };
  const Case cases[] = {
      {&FineRequest::sigma_heading, "sigma_heading", "heading_deg", -1, "-1 is outside [0, 90]"},
      {&FineRequest::sigma_pitch, "sigma_pitch", "pitch_deg", 91, "91 is outside [0, 90]"},
      {&FineRequest::sigma_roll, "sigma_roll", "roll_deg", -0.5, "-0.5 is outside [0, 90]"},
      {&FineRequest::sigma_tracking, "sigma_tracking", "tracking_deg", 100, "100 is outside [0, 90]"},
      {&FineRequest::sigma_encoder, "sigma_encoder", "encoder_deg", -2, "-2 is outside [0, 90]"},
      {&FineRequest::sigma_target, "sigma_target", "target_angle_deg", 95,
       "95 is outside [0, 90]"},
      {&FineRequest::sigma_position, "sigma_position", "position_m", 2e5,
       "200000 is outside [0, 100000]"},
  };
  for (const Case& c : cases) {
    FineRequest r;
    r.*c.member = c.bad;
    EXPECT_EQ(refusal(r, OptionFace::flag), option_name(c.key, OptionFace::flag) + ": " + c.body);
    EXPECT_EQ(refusal(r, OptionFace::keyword), std::string(c.key) + ": " + c.body);
    EXPECT_EQ(config_refusal(fmt::format("{{\"{}\": {}}}", c.field, c.bad)),
              fmt::format("c.json: '{}': {}", c.field, c.body));
  }
  FineRequest r;
  r.sigma_heading = NAN;
  EXPECT_EQ(refusal(r, OptionFace::keyword), "sigma_heading: nan is not finite");
}

TEST(FineRequest, EveryOptionIsChecked) {
  const auto refused = [](auto set, const char* expected) {
    FineRequest r;
    set(r);
    EXPECT_EQ(refusal(r, OptionFace::flag), expected);
  };
  refused([](FineRequest& r) { r.latency = 10.5; }, "--latency: 10.5 is outside [-10, 10]");
  refused([](FineRequest& r) { r.latency = NAN; }, "--latency: nan is not finite");
  refused([](FineRequest& r) { r.refraction_k = 1.5; }, "--refraction-k: 1.5 is outside [-1, 1]");
  refused([](FineRequest& r) { r.wavelength_um = 0.01; },
          "--wavelength-um: 0.01 is outside [0.1, 1e+06]");
  refused([](FineRequest& r) { r.method = "best"; },
          "--method: expected paper, svd or ml, got 'best'");
  refused([](FineRequest& r) { r.format = "xls"; }, "--format: expected csv or tpoint, got 'xls'");
  refused([](FineRequest& r) { r.method = "svd", r.terms = "IE"; },
          "--terms: mount terms are fitted by --method ml only");
  refused([](FineRequest& r) { r.lever_arm = Eigen::Vector3d(2000, 0, 0); },
          "--lever-arm: the lever arm must be finite and at most 1000 m long");
  FineRequest r;
  r.terms = "IE,XX";
  EXPECT_NE(refusal(r, OptionFace::keyword).find("terms: unknown term 'XX'"), std::string::npos);
  r = {};
  r.term_prior = {"CA=-1"};
  EXPECT_EQ(refusal(r, OptionFace::keyword).rfind("term_prior: ", 0), 0u) << refusal(r, OptionFace::keyword);
}

// Each value reaches its own place in the options.
TEST(FineRequest, EveryValueLandsWhereItBelongs) {
  FineRequest r;
  r.sigma_heading = 0.1;
  r.sigma_pitch = 0.2;
  r.sigma_roll = 0.3;
  r.sigma_tracking = 0.4;
  r.sigma_encoder = 0.5;
  r.sigma_target = 0.6;
  r.sigma_position = 7;
  r.latency = -0.25;
  r.lever_arm = Eigen::Vector3d(1, 2, 3);
  r.refraction_k = 0.13;
  r.wavelength_um = 2.2;
  r.given_noise = true;
  r.estimate_lever_arm = true;
  r.seed = 9;
  r.terms = "IE,TF";
  r.noise = nlohmann::json{{"heading_deg", 0.05}, {"tracking_deg", 0.01}};
  Calibration coarse;
  coarse.mount[MountTerm::IE] = 0.001;
  r.coarse = coarse;
  const FineSetup s = fine_setup(r, OptionFace::keyword);
  const NoiseModel& n = s.options.noise;
  EXPECT_EQ(n.heading_deg, 0.1);  // the figure over the profile's
  EXPECT_EQ(n.pitch_deg, 0.2);
  EXPECT_EQ(n.roll_deg, 0.3);
  EXPECT_EQ(n.tracking_deg, 0.4);
  EXPECT_EQ(n.encoder_deg, 0.5);
  EXPECT_EQ(n.target_angle_deg, 0.6);
  EXPECT_EQ(n.position_m, 7);
  EXPECT_EQ(s.options.latency_s, -0.25);
  EXPECT_EQ(s.options.lever_arm_i_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(s.requirements.lever_arm_i_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(s.requirements.refraction_k, 0.13);
  EXPECT_EQ(s.requirements.wavelength_um, 2.2);
  EXPECT_TRUE(s.requirements.encoder && s.requirements.target);
  EXPECT_FALSE(s.options.estimate_noise);
  EXPECT_TRUE(s.options.estimate_lever_arm);
  EXPECT_TRUE(s.options.robust);
  EXPECT_EQ(s.options.seed, 9u);
  EXPECT_EQ(s.options.terms, TermSelection::list);
  EXPECT_TRUE(s.options.term_list[static_cast<int>(MountTerm::IE)]);
  EXPECT_TRUE(s.options.term_list[static_cast<int>(MountTerm::TF)]);
  EXPECT_FALSE(s.options.term_list[static_cast<int>(MountTerm::CA)]);
  EXPECT_EQ(s.options.mount_seed[MountTerm::IE], 0.001);
  EXPECT_FALSE(s.tpoint);
  // Without figures, the profile's stand; eq. 11 is never robust, and the
  // other methods fit no terms.
  r = {};
  r.noise = nlohmann::json{{"heading_deg", 0.05}};
  r.method = "paper";
  const FineSetup p = fine_setup(r, OptionFace::flag);
  EXPECT_EQ(p.options.noise.heading_deg, 0.05);
  EXPECT_EQ(p.options.noise.pitch_deg, NoiseModel{}.pitch_deg);
  EXPECT_FALSE(p.options.robust);
  EXPECT_EQ(p.options.method, FineMethod::paper);
  EXPECT_EQ(p.options.terms, TermSelection::none);
  EXPECT_FALSE(p.options.latency_s);
  r = {};
  r.format = "tpoint";
  r.robust = false;
  const FineSetup t = fine_setup(r, OptionFace::flag);
  EXPECT_TRUE(t.tpoint);
  EXPECT_FALSE(t.options.robust);
  EXPECT_EQ(t.options.terms, TermSelection::automatic);
}

// Issue 28: a misspelt term name gets the term it most likely means.
TEST(FineRequest, AMisspeltTermIsNamed) {
  FineRequest r;
  r.terms = "IE,NPEA";
  EXPECT_NE(refusal(r, OptionFace::flag).find("--terms: unknown term 'NPEA' (did you mean 'NPAE'?)"),
            std::string::npos)
      << refusal(r, OptionFace::flag);
  r = {};
  r.term_prior = {"HSAA=0.1"};
  EXPECT_NE(refusal(r, OptionFace::keyword).find("(did you mean 'HASA'?)"), std::string::npos)
      << refusal(r, OptionFace::keyword);
  r = {};
  r.terms = "IE,QQQQQQ";  // nothing like a term: no guess
  EXPECT_EQ(refusal(r, OptionFace::flag).find("did you mean"), std::string::npos);
}
