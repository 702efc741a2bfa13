// The TPOINT reader and the fine calibration against TPOINT's own fit of a
// real pointing run (MMT 6.5 m, 2020-07-08; ../shared/external, read at run
// time, never copied into the project).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/tpoint.hpp"

using namespace tcal;

namespace {

const std::filesystem::path kMmt = std::filesystem::path(TCAL_SHARED_EXTERNAL) / "mmt-2020-07-08";

/// A TPOINT model file: the `T N rms` line and the `TERM value sigma` lines.
struct TpointModel {
  int n = 0;
  double sky_rms_arcsec = 0;
  std::map<std::string, std::pair<double, double>> terms;  // arcsec
};

TpointModel read_model(const std::filesystem::path& p) {
  std::ifstream f(p);
  TpointModel m;
  std::string line;
  std::getline(f, line);  // caption
  while (std::getline(f, line)) {
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    if (key == "END") break;
    if (key == "T") {
      ss >> m.n >> m.sky_rms_arcsec;
    } else {
      double v = 0, s = 0;
      ss >> v >> s;
      m.terms[key] = {v, s};
    }
  }
  return m;
}

/// TPOINT's unweighted least squares: equal isotropic noise on the sky.
FineOptions tpoint_like() {
  FineOptions o;
  o.noise.heading_deg = o.noise.pitch_deg = o.noise.roll_deg = 0;
  o.noise.encoder_deg = o.noise.target_angle_deg = o.noise.position_m = 0;
  o.noise.tracking_deg = 1.0 * kArcsecDeg;
  o.robust = false;
  o.estimate_noise = false;
  o.terms = TermSelection::list;
  for (MountTerm t : {MountTerm::IE, MountTerm::CA, MountTerm::NPAE, MountTerm::TF})
    o.term_list[static_cast<int>(t)] = true;
  return o;
}

double arcsec(double deg) { return deg / kArcsecDeg; }

/// Compares a fit with a TPOINT model: sky RMS, the terms (NPAE changes sign
/// with the files' mirrored azimuth), TPOINT's σ (its σ is the unweighted
/// one scaled by the sky RMS), and the equivalent IA, AN, AW.
void expect_matches(const FineResult& r, const TpointModel& m, double tol_arcsec,
                    double tol_ca_npae_arcsec) {
  const double rms = arcsec(r.rms_deg);
  EXPECT_NEAR(rms, m.sky_rms_arcsec, 5e-4);
  EXPECT_EQ(static_cast<int>(r.used), m.n);
  for (const char* name : {"IE", "CA", "NPAE", "TF"}) {
    const Parameter* p = r.parameters.find(name);
    ASSERT_TRUE(p && p->fitted) << name;
    const double sign = std::string(name) == "NPAE" ? -1.0 : 1.0;
    const double tol = std::string(name) == "CA" || std::string(name) == "NPAE"
                           ? tol_ca_npae_arcsec : tol_arcsec;
    EXPECT_NEAR(sign * arcsec(p->value), m.terms.at(name).first, tol) << name;
    // σ: ours is for 1″ per axis; TPOINT's is √diag((MᵀM)⁻¹) × sky RMS.
    const double scale = m.sky_rms_arcsec / 1.0;
    EXPECT_NEAR(arcsec(p->sigma) * scale, m.terms.at(name).second, 0.02 * m.terms.at(name).second)
        << name;
  }
  const TpointAxis ax = tpoint_equivalent(r.calibration.T_i_t);
  EXPECT_NEAR(arcsec(ax.IA_deg), m.terms.at("IA").first, tol_ca_npae_arcsec);
  EXPECT_NEAR(arcsec(ax.AN_deg), m.terms.at("AN").first, tol_arcsec);
  EXPECT_NEAR(arcsec(ax.AW_deg), m.terms.at("AW").first, tol_arcsec);
}

}  // namespace

TEST(Tpoint, ReadsAltAzDataWithMirroredAzimuth) {
  std::istringstream in(
      "! comment\nCaption line\n+31 41 19.6 2020 7 8 17.0 746 2608.0 0.5\n"
      "-54.6289727 29.6247480 -54.6287155 29.6280552\n"
      "90 10 270.5 -10\r\nEND\n1 2 3\n");
  const auto s = read_tpoint(in, "t.dat");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0].target_n->az_deg, 234.6289727, 1e-12);
  EXPECT_NEAR(s[0].encoder->az_deg, 234.6287155, 1e-12);
  EXPECT_DOUBLE_EQ(s[0].target_n->el_deg, 29.6247480);
  EXPECT_NEAR(s[1].target_n->az_deg, 90.0, 1e-12);  // east stays east
  EXPECT_NEAR(s[1].encoder->az_deg, 269.5, 1e-12);  // 180 − 270.5, wrapped
  EXPECT_EQ(s[1].line, 5u);
  EXPECT_EQ(s[0].attitude.heading_deg, 0.0);
}

TEST(Tpoint, BadFilesAreRefusedWithLocation) {
  auto error_of = [](const std::string& text) {
    std::istringstream in(text);
    try {
      read_tpoint(in, "t.dat");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("c\np\n1 2 3 x\n"), "t.dat:3:1: expected a sighting 'A_obs E_obs A_raw E_raw' (degrees)");
  EXPECT_EQ(error_of("c\np\n1 95 3 4\n"), "t.dat:3:3: elevation outside [-90, 90]");
  EXPECT_NE(error_of("c\np\n").find("no sightings"), std::string::npos);
  EXPECT_NE(error_of("c\np\n1 nan 3 4\n").find("t.dat:3"), std::string::npos);
}

TEST(Tpoint, ReproducesTpointFitOfTheMmtRun) {
  if (!std::filesystem::exists(kMmt / "bino_20200708.dat"))
    GTEST_SKIP() << "real data absent: " << kMmt << " (../shared/external)";
  const auto s = read_tpoint((kMmt / "bino_20200708.dat").string());
  ASSERT_EQ(s.size(), 73u);
  const FineResult all = fine_calibrate(s, tpoint_like());
  expect_matches(all, read_model(kMmt / "bino_tf.mod"), 0.05, 0.3);

  // bino_masked.mod leaves out sightings 3, 4 and 5.
  std::vector<Sighting> masked;
  for (std::size_t k = 0; k < s.size(); ++k)
    if (k < 2 || k > 4) masked.push_back(s[k]);
  const FineResult m = fine_calibrate(masked, tpoint_like());
  expect_matches(m, read_model(kMmt / "bino_masked.mod"), 0.05, 0.3);
}

TEST(Tpoint, DefaultFindsTheOutliersAndThePhysicalTermsOfTheMmtRun) {
  // Issue 17: without any noise figure or term list, the default fit finds
  // the three sightings the observatory masked, fits IE, CA and TF (NPAE is
  // not significant; the elevation harmonics are what IE and TF already
  // explain) and reaches TPOINT's masked sky RMS within 3 %.
  if (!std::filesystem::exists(kMmt / "bino_20200708.dat"))
    GTEST_SKIP() << "real data absent: " << kMmt << " (../shared/external)";
  const auto s = read_tpoint((kMmt / "bino_20200708.dat").string());
  FineOptions o;
  o.terms = TermSelection::automatic;
  const FineResult r = fine_calibrate(s, o);
  std::vector<std::string> fitted, excluded;
  for (const auto& d : kMountTermTable)
    if (r.terms_fitted[static_cast<int>(d.id)]) fitted.push_back(d.name);
  for (const auto& x : r.residuals)
    if (x.outlier) excluded.push_back(x.id);
  EXPECT_EQ(fitted, (std::vector<std::string>{"IE", "CA", "TF"}));
  EXPECT_EQ(excluded, (std::vector<std::string>{"3", "4", "5"}));
  const TpointModel masked = read_model(kMmt / "bino_masked.mod");
  EXPECT_NEAR(arcsec(r.rms_deg), masked.sky_rms_arcsec, 0.03 * masked.sky_rms_arcsec);
  // The terms where TPOINT's masked fit has them (CA within its large σ).
  EXPECT_NEAR(arcsec(r.calibration.mount[MountTerm::IE] * 180 / kPi), masked.terms.at("IE").first,
              3 * masked.terms.at("IE").second);
  EXPECT_NEAR(arcsec(r.calibration.mount[MountTerm::TF] * 180 / kPi), masked.terms.at("TF").first,
              3 * masked.terms.at("TF").second);
}
