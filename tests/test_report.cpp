// The calibration report: axis scaling against its closed form, SVG point
// positions, escaping, and the readers' errors.
#include <gtest/gtest.h>

#include <sstream>

#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/report.hpp"

namespace tcal {
namespace {

struct Point {
  double x, y;
};

/// The points of the SVG elements that start with `open` and carry two
/// quoted numbers after `xa` and `ya` (a plain scan: GCC 12's <regex> trips
/// -Wmaybe-uninitialized under the sanitizers' optimisation).
std::vector<Point> points(const std::string& svg, const std::string& open, const std::string& xa,
                          const std::string& ya) {
  std::vector<Point> v;
  for (std::size_t at = svg.find(open); at != std::string::npos; at = svg.find(open, at + 1)) {
    const std::size_t x = svg.find(xa, at), y = svg.find(ya, at);
    if (x == std::string::npos || y == std::string::npos) break;
    v.push_back({std::stod(svg.substr(x + xa.size())), std::stod(svg.substr(y + ya.size()))});
  }
  return v;
}

std::vector<Point> circles(const std::string& svg) {
  return points(svg, "<circle class=\"pt\" ", "cx=\"", "cy=\"");
}

std::vector<Point> crosses(const std::string& svg) {
  return points(svg, "<path class=\"flagged\" ", "data-x=\"", "data-y=\"");
}

TEST(Report, HtmlEscapeReplacesEveryMarkupCharacter) {
  EXPECT_EQ(html_escape("<script>alert('x') & \"y\"</script>"),
            "&lt;script&gt;alert(&#39;x&#39;) &amp; &quot;y&quot;&lt;/script&gt;");
  EXPECT_EQ(html_escape("ΔE 0.5°"), "ΔE 0.5°");  // UTF-8 passes through
}

TEST(Report, NiceStepIsOneTwoFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(nice_step(1.0, 5), 0.2);
  EXPECT_DOUBLE_EQ(nice_step(0.03, 5), 0.01);  // raw 0.006 → 0.01
  EXPECT_DOUBLE_EQ(nice_step(7.0, 5), 2.0);    // raw 1.4 → 2
  EXPECT_DOUBLE_EQ(nice_step(0.3, 3), 0.1);    // raw 0.1 exactly, not 0.2
  EXPECT_DOUBLE_EQ(nice_step(2400, 5), 500);
  EXPECT_THROW(nice_step(0, 5), Error);
}

TEST(Report, NiceDomainWidensToMultiplesOfTheStep) {
  const AxisDomain d = nice_domain(0.13, 0.87);  // step nice_step(0.74) = 0.2
  EXPECT_DOUBLE_EQ(d.step, 0.2);
  EXPECT_NEAR(d.lo, 0.0, 1e-15);
  EXPECT_NEAR(d.hi, 1.0, 1e-15);
  const AxisDomain s = nice_domain(-0.012, 0.03, true);  // m 0.03, step 0.02 → ±0.04
  EXPECT_DOUBLE_EQ(s.step, 0.02);
  EXPECT_NEAR(s.lo, -0.04, 1e-15);
  EXPECT_NEAR(s.hi, 0.04, 1e-15);
  const AxisDomain z = nice_domain(5, 5);  // degenerate: ±10 % around it
  EXPECT_LE(z.lo, 4.5);
  EXPECT_GE(z.hi, 5.5);
}

TEST(Report, PointsSitWhereTheAxisMapPutsThem) {
  ScatterPlot p;
  p.x = {10, 100, 350};
  p.y = {-0.01, 0.0, 0.025};
  p.labels = {"a", "b", "c"};
  p.x_domain = AxisDomain{0, 360, 45};
  p.symmetric_y = true;
  p.width = 520;
  p.height = 300;
  const auto pts = circles(render_svg(p));
  ASSERT_EQ(pts.size(), 3u);
  // Closed form: x from 64 to 520 − 16 = 504 over 0…360; y domain ±0.04
  // (m = 0.025, step 0.02), from 300 − 44 = 256 at −0.04 up to 28 at +0.04.
  for (std::size_t i = 0; i < 3; ++i) {
    const double cx = 64 + p.x[i] / 360 * 440;
    const double cy = 256 - (p.y[i] + 0.04) / 0.08 * 228;
    EXPECT_NEAR(pts[i].x, cx, 0.006) << i;
    EXPECT_NEAR(pts[i].y, cy, 0.006) << i;
  }
  // A positive residual is drawn above the zero line (SVG y grows down).
  EXPECT_LT(pts[2].y, pts[1].y);
  EXPECT_NEAR(pts[1].y, 142, 0.006);
}

TEST(Report, FlaggedPointsAreCrossesAtTheirPlace) {
  ScatterPlot p;
  p.x = {1, 2, 3};
  p.y = {1, 2, 4};
  p.flagged = {false, true, false};
  const std::string svg = render_svg(p);
  const auto pts = circles(svg);
  const auto x = crosses(svg);
  ASSERT_EQ(pts.size(), 2u);
  ASSERT_EQ(x.size(), 1u);
  // x: nice_domain(1, 3) = [1, 3] (step 0.5); y: nice_domain(1, 4) = [1, 4] (step 1).
  EXPECT_NEAR(x[0].x, 64 + (2.0 - 1) / 2 * 440, 0.006);
  EXPECT_NEAR(x[0].y, 256 - (2.0 - 1) / 3 * 228, 0.006);
  EXPECT_NEAR(pts[1].x, 504, 0.006);
  EXPECT_NEAR(pts[1].y, 28, 0.006);
}

TEST(Report, FieldOfViewPlotHasEqualScales) {
  ScatterPlot p;
  p.x = {0.01, -0.2};
  p.y = {0.3, 0.0};
  p.equal_axes = true;
  p.half_box = 0.5;
  p.width = p.height = 340;
  const PlotGeometry g = plot_geometry(p);
  // Domain ±0.5 on both axes (the box), a square of side
  // min(340 − 64 − 16, 340 − 28 − 44) = 260 px from (64, 28).
  EXPECT_NEAR(g.x_domain.hi, 0.5, 1e-15);
  EXPECT_NEAR(g.y_domain.lo, -0.5, 1e-15);
  EXPECT_NEAR(g.x.p1 - g.x.p0, 260, 1e-12);
  EXPECT_NEAR(g.y.p0 - g.y.p1, 260, 1e-12);
  const auto pts = circles(render_svg(p));
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_NEAR(pts[0].x, 64 + (0.01 + 0.5) * 260, 0.006);
  EXPECT_NEAR(pts[0].y, 288 - (0.3 + 0.5) * 260, 0.006);
  EXPECT_NEAR(pts[1].x, 64 + (-0.2 + 0.5) * 260, 0.006);
  EXPECT_NEAR(pts[1].y, 288 - 0.5 * 260, 0.006);
}

const char* kResiduals =
    "id,line,residual_az_deg,residual_el_deg,residual_deg,normalized,outlier\n"
    "s1,2,0.010000000,-0.020000000,0.022360680,1.5,0\n"
    "<script>alert(1)</script>,3,0.300000000,0.400000000,0.500000000,9.0,1\n";

TEST(Report, ReadsResidualsAndJoinsEncoderReadings) {
  std::istringstream in(kResiduals);
  auto rows = read_residuals(in, "res.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].id, "<script>alert(1)</script>");
  EXPECT_TRUE(rows[1].outlier);
  EXPECT_DOUBLE_EQ(rows[0].el_deg, -0.02);
  std::istringstream s(
      "id,ins_heading_deg,encoder_az_deg,encoder_el_deg\n"
      "s1,0,123.5,4.25\n"
      "<script>alert(1)</script>,0,-10,2\n");
  join_encoder_readings(rows, s, "s.csv");
  EXPECT_DOUBLE_EQ(*rows[0].encoder_az_deg, 123.5);
  EXPECT_DOUBLE_EQ(*rows[1].encoder_el_deg, 2.0);
  std::istringstream wrong("id,encoder_az_deg,encoder_el_deg\nx,1,2\ny,3,4\n");
  try {
    join_encoder_readings(rows, wrong, "w.csv");
    FAIL() << "a different id must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("w.csv:2"), std::string::npos) << e.what();
  }
}

TEST(Report, ResidualErrorsNameFileLineColumn) {
  std::istringstream missing(
      "id,line,residual_az_deg,residual_el_deg,residual_deg,normalized\ns,2,0,0,0,0\n");
  try {
    read_residuals(missing, "r.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r.csv:1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'outlier'"), std::string::npos) << e.what();
  }
  std::istringstream bad(
      "id,line,residual_az_deg,residual_el_deg,residual_deg,normalized,outlier\ns,2,0,x,0,0,0\n");
  try {
    read_residuals(bad, "r.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(e.column(), 7u);  // the 4th field: s,2,0,x
  }
  std::istringstream flag(
      "id,line,residual_az_deg,residual_el_deg,residual_deg,normalized,outlier\ns,2,0,0,0,0,yes\n");
  EXPECT_THROW(read_residuals(flag, "r.csv"), InputError);
  std::istringstream empty(
      "id,line,residual_az_deg,residual_el_deg,residual_deg,normalized,outlier\n");
  EXPECT_THROW(read_residuals(empty, "r.csv"), InputError);
}

const char* kVerify =
    "id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,display_az_deg,display_el_deg,target_az_deg,"
    "target_el_deg,error_az_deg,error_el_deg,error_deg,in_fov,pass\n"
    "v1,1,2,3,10,1,10.01,1.02,-0.01,-0.02,0.0223,1,1\n"
    "v<b>2,1,2,3,10,1,10.9,1,-0.9,0,0.9,0,0\n";

TEST(Report, ReadsTheVerificationTable) {
  std::istringstream in(kVerify);
  const auto v = read_verify_table(in, "t.csv");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_TRUE(v[0].pass);
  EXPECT_FALSE(v[1].pass);
  EXPECT_DOUBLE_EQ(v[1].error_az_deg, -0.9);
  std::istringstream missing("id,pass\nv,1\n");
  try {
    read_verify_table(missing, "t.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.csv:1"), std::string::npos) << e.what();
  }
}

ReportInput example_input() {
  ReportInput in;
  in.calibration = parse_calibration(
      R"({"format":"tcal-calibration","version":1,"kind":"fine","T_i_t":[[1,0,0],[0,1,0],[0,0,1]],
          "fit":{"sightings":2,"warnings":["<img src=x onerror=alert(1)>"],"excluded":["<script>alert(1)</script>"]},
          "provenance":{"command":"fine","input":"a<b>.csv"}})",
      "cal.json");
  in.calibration_source = "cal.json";
  std::istringstream r(kResiduals), v(kVerify);
  in.residuals = read_residuals(r, "res.csv");
  in.residuals_source = "res.csv";
  in.verify = read_verify_table(v, "t.csv");
  in.verify_source = "t.csv";
  in.time_utc = "2026-12-13T00:00:00Z";
  return in;
}

TEST(Report, EscapesEveryTextFromTheInputs) {
  const std::string html = render_report(example_input());
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("v<b>2"), std::string::npos);
  EXPECT_EQ(html.find("a<b>.csv"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("&lt;img src=x onerror=alert(1)&gt;"), std::string::npos);
  EXPECT_NE(html.find("v&lt;b&gt;2"), std::string::npos);
}

TEST(Report, ShowsVerdictExclusionsAndPlots) {
  const std::string html = render_report(example_input());
  EXPECT_NE(html.find("<span class=\"fail\">FAIL</span>, 1 of 2 rows pass"), std::string::npos);
  EXPECT_NE(html.find("the verification fails on 1 of 2 rows"), std::string::npos);
  // One excluded residual: a cross in the field-of-view plot and a row in its table.
  EXPECT_NE(html.find("<table class=\"excluded\">"), std::string::npos);
  EXPECT_NE(html.find("class=\"flagged\""), std::string::npos);
  // Without encoder readings the plots against azimuth and elevation are left out, said so.
  EXPECT_EQ(html.find("vs azimuth"), std::string::npos);
  EXPECT_NE(html.find("--sightings"), std::string::npos);
  // No network and no script: nothing refers outside the file.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  std::string rest = html;
  const std::string ns = "xmlns=\"http://www.w3.org/2000/svg\"";
  for (auto at = rest.find(ns); at != std::string::npos; at = rest.find(ns))
    rest.erase(at, ns.size());
  EXPECT_EQ(rest.find("://"), std::string::npos);  // no URL but the SVG namespace
}

TEST(Report, PlotsAgainstAzimuthWithEncoderReadings) {
  ReportInput in = example_input();
  (*in.residuals)[0].encoder_az_deg = -90;  // drawn at 270
  (*in.residuals)[0].encoder_el_deg = 5;
  (*in.residuals)[1].encoder_az_deg = 45;
  (*in.residuals)[1].encoder_el_deg = 10;
  const std::string html = render_report(in);
  const auto start = html.find("ΔA·cos E vs azimuth");
  ASSERT_NE(start, std::string::npos);
  const std::string svg = html.substr(html.rfind("<svg", start),
                                      html.find("</svg>", start) - html.rfind("<svg", start));
  const auto pts = circles(svg);
  ASSERT_EQ(pts.size(), 1u);
  EXPECT_NEAR(pts[0].x, 64 + 270.0 / 360 * 440, 0.006);
}

TEST(Report, MalformedBlockNamesItsKey) {
  const std::string text =
      "{\"format\":\"tcal-calibration\",\"version\":1,\"kind\":\"fine\",\n"
      "\"T_i_t\":[[1,0,0],[0,1,0],[0,0,1]],\n"
      "\"correlation\":{\"parameters\":[\"a\",\"b\"],\n  \"matrix\":[[1,0],[0]]}}";
  ReportInput in;
  in.calibration = parse_calibration(text, "c.json");
  in.calibration_source = "c.json";
  try {
    render_report(in, text);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "c.json");
    EXPECT_EQ(e.line(), 4u);
    EXPECT_EQ(e.column(), 3u);
    EXPECT_NE(std::string(e.what()).find("2×2 matrix"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tcal

namespace tcal {
namespace {

TEST(Report, InServiceShowsAMonitorRunWithItsThreshold) {
  // Three sighting events, an alarm at the third, a summary: the score and
  // CUSUM plots, the threshold as a dashed line at its place, the alarm a
  // cross, the moved parameter and a warning.
  std::istringstream lines(
      "{\"event\":\"sighting\",\"index\":1,\"id\":\"a\",\"score\":0.5,\"statistic\":0.0,"
      "\"threshold\":4.0}\n"
      "{\"event\":\"sighting\",\"index\":2,\"id\":\"b\",\"score\":3.0,\"statistic\":1.0,"
      "\"threshold\":4.0}\n"
      "{\"event\":\"sighting\",\"index\":3,\"id\":\"c\",\"score\":7.0,\"statistic\":6.0,"
      "\"threshold\":4.0}\n"
      "{\"event\":\"alarm\",\"index\":3,\"id\":\"c\",\"score\":7.0,\"statistic\":6.0,"
      "\"threshold\":4.0}\n"
      "{\"event\":\"summary\",\"alarms\":1,\"sightings\":3,\"detector\":{\"threshold\":4.0,"
      "\"arl0\":1e7,\"k\":1.0},\"estimate\":{\"window\":3,\"moved_most\":{\"name\":\"rot_z\","
      "\"unit\":\"deg\",\"moved\":0.05,\"sigma\":0.001,\"z\":7.5}}}\n");
  ReportInput in = example_input();
  in.in_service = read_in_service(lines, "mon.jsonl");
  in.in_service_source = "mon.jsonl";
  const std::string html = render_report(in);
  EXPECT_NE(html.find("<h2 id=\"in-service\">In service</h2>"), std::string::npos);
  EXPECT_NE(html.find("1 ALARM(S)</span> over 3 sightings"), std::string::npos);
  EXPECT_NE(html.find("moved most: rot_z by +0.050000 ± 0.001000 deg"), std::string::npos);
  EXPECT_NE(html.find("the monitor raised an alarm"), std::string::npos);
  EXPECT_NE(html.find("monitor: CUSUM and its threshold"), std::string::npos);
  // The threshold line sits where the y map puts 4.0.
  ScatterPlot stat;
  stat.x = {1, 2, 3, 3};
  stat.y = {0, 1, 6, 6};
  stat.threshold_y = 4.0;
  const std::string svg = render_svg(stat);
  const PlotGeometry g = plot_geometry(stat);
  const auto at = svg.find("<line class=\"threshold\"");
  ASSERT_NE(at, std::string::npos);
  EXPECT_NEAR(std::stod(svg.substr(svg.find("y1=\"", at) + 4)), g.y.pixel(4.0), 0.01);
  // A threshold above the data widens the domain to show it.
  stat.threshold_y = 20.0;
  EXPECT_GE(plot_geometry(stat).y_domain.hi, 20.0);
}

TEST(Report, InServiceShowsACheckAndRefusesOtherJson) {
  std::istringstream check(
      "{\n \"verdict\": \"recalibrate\",\n \"test\": {\"statistic\": \"F\", \"value\": 9.5, "
      "\"threshold\": 2.1, \"level\": 0.05, \"p_value\": 1e-6},\n \"moved_most\": {\"name\": "
      "\"IE\", \"unit\": \"deg\", \"moved\": 0.05, \"sigma\": 0.002, \"z\": 9.0},\n "
      "\"residuals\": [{\"id\": \"v1\", \"normalized2\": 30.0}, {\"id\": \"v2\", "
      "\"normalized2\": 25.0}]\n}\n");
  ReportInput in = example_input();
  in.in_service = read_in_service(check, "check.json");
  in.in_service_source = "check.json";
  const std::string html = render_report(in);
  EXPECT_NE(html.find("<span class=\"fail\">RECALIBRATE</span>; F = 9.5"), std::string::npos);
  EXPECT_NE(html.find("moved most: IE by +0.050000"), std::string::npos);
  EXPECT_NE(html.find("check: squared normalised residual per sighting"), std::string::npos);
  std::istringstream bad("{\"event\":\"sighting\"}\nnot json\n");
  try {
    read_in_service(bad, "bad.jsonl");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.jsonl:2:1:"), std::string::npos) << e.what();
  }
  std::istringstream empty("");
  EXPECT_THROW(read_in_service(empty, "empty.jsonl"), InputError);
}

}  // namespace
}  // namespace tcal
