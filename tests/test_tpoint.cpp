// The TPOINT reader and the fine calibration against TPOINT's own fit of a
// real pointing run (MMT 6.5 m, 2020-07-08; ../shared/external, read at run
// time, never copied into the project).
#include <gtest/gtest.h>

#include <algorithm>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/sightings.hpp"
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

namespace {

/// The message of the InputError that reading `text` throws, "no error" if none.
std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    read_tpoint(in, "t.dat");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// Made-up but real-looking TPOINT records (the real files stay in
// ../shared/external): a caption, MMT-like run parameters and two sightings
// whose north-based azimuths are 180 − A by hand: 56.543211 / 56.5428766 and
// 190.25 / 190.2497.
const std::string kCaption = "Test telescope pointing run 2024-03-02\n";
const std::string kRun = "+31 41 19.6 2024 3 2 12.5 745 2608.0 0.35\n";
const std::string kTwo =
    "123.4567890 45.1234567 123.4571234 45.1298765\n"
    "-10.2500000 30.5000000 -10.2497000 30.5061000\n";

/// The two sightings of kTwo, read from `text`, at lines `first` and `first + 1`.
void expect_two(const std::string& text, std::size_t first_line, std::size_t second_line) {
  std::istringstream in(text);
  std::vector<Sighting> s;
  ASSERT_NO_THROW(s = read_tpoint(in, "t.dat")) << error_of(text);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0].target_n->az_deg, 56.543211, 1e-9);
  EXPECT_NEAR(s[0].target_n->el_deg, 45.1234567, 1e-12);
  EXPECT_NEAR(s[0].encoder->az_deg, 56.5428766, 1e-9);
  EXPECT_NEAR(s[0].encoder->el_deg, 45.1298765, 1e-12);
  EXPECT_NEAR(s[1].target_n->az_deg, 190.25, 1e-9);
  EXPECT_NEAR(s[1].encoder->az_deg, 190.2497, 1e-9);
  EXPECT_NEAR(s[1].encoder->el_deg, 30.5061, 1e-12);
  EXPECT_EQ(s[0].line, first_line);
  EXPECT_EQ(s[1].line, second_line);
  EXPECT_EQ(s[0].id, "1");
  EXPECT_EQ(s[1].id, "2");
}

}  // namespace

TEST(Tpoint, BadFilesAreRefusedWithLocation) {
  const std::string head = "c\n+31 41 19.6\n";
  EXPECT_EQ(error_of(head + "1 2 3 x\n"), "t.dat:3:7: E_raw 'x' is not a number");
  EXPECT_EQ(error_of(head + "1 95 3 4\n"), "t.dat:3:3: E_obs 95 is outside [-90, 90]");
  EXPECT_EQ(error_of(head + "1 2 800 4\n"), "t.dat:3:5: A_raw 800 is outside [-720, 720]");
  EXPECT_EQ(error_of(head + "1 2 3\n"),
            "t.dat:3:6: expected a sighting 'A_obs E_obs A_raw E_raw' (degrees), found 3 fields");
  EXPECT_EQ(error_of(head), "t.dat:2: no sightings in the TPOINT file");
  EXPECT_EQ(error_of(head + "END\n1 2 3 4\n"), "t.dat:3: no sightings in the TPOINT file");
  EXPECT_EQ(error_of("! only a comment\n"),
            "t.dat:1: no caption, run parameters or sightings in the TPOINT file");
}

TEST(Tpoint, OptionRecordBeforeTheCaption) {
  // Issue: `: ALTAZ` took the caption's place, the caption the run
  // parameters', and the run parameters were read as a sighting.
  expect_two(": ALTAZ\n" + kCaption + kRun + kTwo + "END\n", 4, 5);
}

TEST(Tpoint, OptionRecordsBetweenTheCaptionAndTheRunParameters) {
  expect_two(kCaption + ": ALTAZ\n: NODA\n: ALLSKY\n:J2000\n" + kRun + kTwo + "END\n", 7, 8);
  // Before and after the caption at once, comments among them.
  expect_two(":ALTAZ\n! the caption\n" + kCaption + "! options\n: NODA\n" + kRun + kTwo, 7, 8);
}

TEST(Tpoint, CrlfLineEnds) {
  std::string text = "! comment\n: ALTAZ\n" + kCaption + ": NODA\n" + kRun + kTwo + "END\n";
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  expect_two(crlf, 6, 7);
  // A CR does not hide a record's meaning: EQUAT is still seen, a bad
  // number still named without the CR.
  EXPECT_EQ(error_of("c\r\n: EQUAT\r\n"),
            "t.dat:2:3: option EQUAT: equatorial (RA/Dec) data; tcal reads TPOINT alt-az data "
            "files only");
  EXPECT_EQ(error_of("c\r\n+31 41 19.6\r\n1 2 3 +-4\r\n"),
            "t.dat:3:7: E_raw '+-4' is not a number");
}

TEST(Tpoint, BlankLinesCommentsAndAMissingEnd) {
  // Blank and blank-only lines anywhere, trailing comments on the run
  // parameters and sightings, a '!' inside the caption kept as text, no END.
  const std::string text = "\n  \t\n! header\nRun 7 ! clear sky\n\n" +
                           std::string("+31 41 19.6 2024 3 2  ! MMT\n") + "\n" +
                           "123.4567890 45.1234567 123.4571234 45.1298765 ! star 1\n" + "\r\n" +
                           "-10.2500000 30.5000000 -10.2497000 30.5061000 17 x\n";
  expect_two(text, 8, 10);
  // Without END the last line counts; after END nothing is read.
  expect_two(kCaption + kRun + kTwo + "END\n1 2 3\nnot read\n", 3, 4);
}

TEST(Tpoint, MissingCaptionOrRunParametersAreRefused) {
  // No caption: the run parameters where the caption should be.
  EXPECT_EQ(error_of(kRun + kTwo),
            "t.dat:1:1: expected the caption (TPOINT's first record, a line of text) before the "
            "run parameters, found a line of numbers");
  // Neither: the first sighting where the caption should be.
  EXPECT_EQ(error_of(": ALTAZ\n" + kTwo),
            "t.dat:2:1: expected the caption (TPOINT's first record, a line of text) before the "
            "run parameters, found a line of numbers");
  // No run parameters: the first sighting in their place.
  const std::string run_parameters =
      "expected TPOINT's run parameters 'latitude_deg latitude_arcmin latitude_arcsec [year "
      "month day [temperature pressure height humidity ...]]'";
  const std::string expected_run = run_parameters + ": ";
  EXPECT_EQ(error_of(kCaption + kTwo),
            "t.dat:2:1: " + expected_run + "latitude degrees '123.4567890' is not a whole number");
  EXPECT_EQ(error_of(kCaption + ": ALTAZ\n" + "90 10 270.5 -10\n"),
            "t.dat:3:7: " + expected_run + "latitude arcseconds '270.5' is outside [0, 60)");
  EXPECT_EQ(error_of(kCaption + "45 30 50 12 17 3\n"),
            "t.dat:2:10: " + expected_run + "year 12 is outside [1000, 9999]");
  EXPECT_EQ(error_of(kCaption + "45 30 50 2024\n"),
            "t.dat:2:14: " + expected_run + "the date needs year, month and day");
  EXPECT_EQ(error_of(kCaption + "45 61 50\n"),
            "t.dat:2:4: " + expected_run + "latitude arcminutes 61 is outside [0, 59]");
  EXPECT_EQ(error_of(kCaption + "params\n"),
            "t.dat:2:1: " + expected_run + "latitude degrees 'params' is not a number");
  EXPECT_EQ(error_of(kCaption + "45 30\n"),
            "t.dat:2:6: " + expected_run +
                "the latitude needs degrees, arcminutes and arcseconds, the line has 2 fields");
  EXPECT_EQ(error_of(kCaption), "t.dat:1: " + run_parameters + " after the caption, found none");
  // A caption of three numbers that are no latitude is still a caption.
  expect_two("2024 03 02\n" + kRun + kTwo, 3, 4);
}

TEST(Tpoint, OptionRecordsThatChangeTheDataAreRefused) {
  EXPECT_EQ(error_of(kCaption + ":EQUAT\n" + kRun + kTwo),
            "t.dat:2:2: option EQUAT: equatorial (RA/Dec) data; tcal reads TPOINT alt-az data "
            "files only");
  EXPECT_EQ(error_of(kCaption + kRun + ": NODA\n" + kTwo),
            "t.dat:3:1: option record after the run parameters (TPOINT's option records come "
            "before the run-parameter line)");
}

TEST(Tpoint, NumbersHaveTheCsvReadersSyntax) {
  // Each text is refused in a sighting, in the run parameters and by the
  // sightings CSV reader, with the same words.
  const std::pair<std::string, std::string> cases[] = {
      {"+-27.17", "is not a number"}, {"0x10", "is not a number"},  {"1e", "is not a number"},
      {"1e+", "is not a number"},     {"inf", "is not finite"},     {"nan", "is not finite"},
      {"-infinity", "is not finite"}, {"1e999", "is out of range"}, {"--1", "is not a number"},
      {"1.2.3", "is not a number"},   {".", "is not a number"}};
  for (const auto& [text, words] : cases) {
    const std::string quoted = "'" + text + "' " + words;
    EXPECT_EQ(error_of(kCaption + kRun + "123.4 " + text + " 123.4 45.1\n"),
              "t.dat:3:7: E_obs " + quoted);
    EXPECT_EQ(error_of(kCaption + "+31 41 19.6 2024 3 2 " + text + " 745\n").substr(0, 11),
              "t.dat:2:22:");
    EXPECT_NE(error_of(kCaption + "+31 41 19.6 2024 3 2 " + text + " 745\n")
                  .find("temperature " + quoted),
              std::string::npos);
    std::istringstream csv(
        "ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,target_az_deg,"
        "target_el_deg\n0,0,0,10," +
        text + ",10,20\n");
    try {
      read_sightings(csv, "s.csv", {true, true});
      ADD_FAILURE() << "the CSV reader took " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), "s.csv:2:10: column 'encoder_el_deg': " + quoted);
    }
  }
  // A leading '+' alone is a sign, as in the CSV reader.
  expect_two(kCaption + kRun + "+123.4567890 +45.1234567 +123.4571234 +45.1298765\n" +
                 "-10.2500000 30.5000000 -10.2497000 30.5061000\n",
             3, 4);
}

TEST(Tpoint, SightingsAreHandedOverOneByOne) {
  // for_each_tpoint_sighting keeps nothing: each sighting reaches the
  // caller as soon as its line is read (the stream is then just past that
  // line), in order, and the count comes back.
  const std::string text = kCaption + kRun + kTwo + kTwo;
  std::istringstream in(text);
  std::vector<std::size_t> lines;
  std::vector<std::streamoff> read_up_to;
  const std::size_t n = for_each_tpoint_sighting(in, "t.dat", [&](const Sighting& s) {
    lines.push_back(s.line);
    read_up_to.push_back(in.tellg());
  });
  EXPECT_EQ(n, 4u);
  EXPECT_EQ(lines, (std::vector<std::size_t>{3, 4, 5, 6}));
  const auto end_of_line = [&](std::size_t lineno) {
    std::size_t at = 0;
    for (std::size_t k = 0; k < lineno; ++k) at = text.find('\n', at) + 1;
    return static_cast<std::streamoff>(at);
  };
  ASSERT_EQ(read_up_to.size(), 4u);
  EXPECT_EQ(read_up_to[0], end_of_line(3));
  EXPECT_EQ(read_up_to[2], end_of_line(5));
}

TEST(Tpoint, ReadsBothRealMmtRunsAndTheirOptionRecordVariants) {
  // The real files (no option records) and the same text with option
  // records before the caption and before the run parameters read the same
  // sightings; the first sighting against the file's own numbers.
  struct Run {
    const char* path;
    std::size_t n;
    double a_obs, e_obs, a_raw, e_raw;  // the first sighting line, as written in the file
  };
  const std::filesystem::path ext(TCAL_SHARED_EXTERNAL);
  for (const Run& r :
       {Run{"mmt-2020-07-08/bino_20200708.dat", 73, -54.6289727, 29.6247480, -54.6287155,
            29.6280552},
        Run{"mmt-2020-09-29/hecto.dat", 72, 198.5131767, 81.0509335, -161.12686, 81.0560000}}) {
    const auto path = ext / r.path;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "real data absent: " << path;
    const auto plain = read_tpoint(path.string());
    ASSERT_EQ(plain.size(), r.n) << r.path;
    EXPECT_EQ(plain[0].line, 16u);
    EXPECT_NEAR(plain[0].target_n->az_deg, wrap_0_360_deg(180 - r.a_obs), 1e-12);
    EXPECT_DOUBLE_EQ(plain[0].target_n->el_deg, r.e_obs);
    EXPECT_NEAR(plain[0].encoder->az_deg, wrap_0_360_deg(180 - r.a_raw), 1e-12);
    EXPECT_DOUBLE_EQ(plain[0].encoder->el_deg, r.e_raw);

    std::ifstream f(path);
    std::stringstream whole;
    whole << f.rdbuf();
    // Insert options before the caption (after the comment block) and
    // between the caption and the run parameters.
    std::string text = whole.str();
    std::istringstream lines_in(text);
    std::string line, with_options;
    bool caption_seen = false;
    while (std::getline(lines_in, line)) {
      const bool record = !line.empty() && line[0] != '!';
      if (record && !caption_seen) with_options += ": ALTAZ\n";
      with_options += line + "\n";
      if (record && !caption_seen) {
        with_options += ": NODA\n: ALLSKY\n";
        caption_seen = true;
      }
    }
    std::istringstream in(with_options);
    const auto opt = read_tpoint(in, r.path);
    ASSERT_EQ(opt.size(), plain.size());
    for (std::size_t k = 0; k < opt.size(); ++k) {
      EXPECT_EQ(opt[k].line, plain[k].line + 3);
      EXPECT_EQ(opt[k].target_n->az_deg, plain[k].target_n->az_deg);
      EXPECT_EQ(opt[k].target_n->el_deg, plain[k].target_n->el_deg);
      EXPECT_EQ(opt[k].encoder->az_deg, plain[k].encoder->az_deg);
      EXPECT_EQ(opt[k].encoder->el_deg, plain[k].encoder->el_deg);
    }
  }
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

/// The terms of the observatory's one-line model file (bino_tf_tx.mod:
/// `|`-separated, `TERM|value|sigma` triples, arcsec; README).
std::map<std::string, std::pair<double, double>> read_one_line_model(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string line, tok;
  std::getline(in, line);
  std::vector<std::string> t;
  std::stringstream ss(line);
  while (std::getline(ss, tok, '|')) {
    const auto b = tok.find_first_not_of(' '), e = tok.find_last_not_of(' ');
    t.push_back(b == std::string::npos ? "" : tok.substr(b, e - b + 1));
  }
  std::map<std::string, std::pair<double, double>> terms;
  for (std::size_t k = 0; k + 2 < t.size(); ++k)
    if (mount_term_from_name(t[k]) || t[k] == "IA" || t[k] == "AN" || t[k] == "AW")
      terms[t[k]] = {std::stod(t[k + 1]), std::stod(t[k + 2])};
  return terms;
}

TEST(Tpoint, DefaultFindsTheOutliersAndThePhysicalTermsOfTheMmtRun) {
  // Without any noise figure or term list, the default fit finds the three
  // sightings the observatory masked and fits the flexure the observatory
  // went on with, TF and TX together (issue 24: the README's earlier
  // expectation "IE, CA and TF" was wrong; TX is 6σ in bino_tf_tx.mod, and
  // without it the held-out error is 25 % worse, bench/bench_cv_tpoint.py).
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
  EXPECT_EQ(fitted, (std::vector<std::string>{"IE", "CA", "TF", "TX"}));
  for (const char* id : {"3", "4", "5"})
    EXPECT_NE(std::find(excluded.begin(), excluded.end(), id), excluded.end()) << id;
  EXPECT_LE(excluded.size(), 5u);
  // The observatory's model: the in-sample sky RMS, and IE, TF, TX within
  // 3σ of its values (its CA and NPAE are 3–5″ uncertain, correlated).
  const auto model = read_one_line_model(kMmt / "bino_tf_tx.mod");
  EXPECT_LT(arcsec(r.rms_deg), 1.03 * 0.9526);
  for (const MountTerm t : {MountTerm::IE, MountTerm::TF, MountTerm::TX}) {
    const auto& [value, sigma] = model.at(mount_term_name(t));
    EXPECT_NEAR(arcsec(r.calibration.mount[t] * 180 / kPi), value, 3 * sigma) << mount_term_name(t);
  }
}
