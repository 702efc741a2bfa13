#include "tcal/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <istream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/pointing.hpp"
#include "tcal/rotation.hpp"
#include "tcal/utc_time.hpp"
#include "tcal/version.hpp"

namespace tcal {

using nlohmann::json;

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

double nice_step(double span, int target) {
  if (!(span > 0) || !std::isfinite(span) || target < 1)
    throw Error("nice_step: the span must be positive and finite");
  const double raw = span / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0})
    // The tolerance keeps 0.3/3 = 0.09999… from stepping up to 0.2.
    if (m * p >= raw * (1 - 1e-12)) return m * p;
  return 10 * p;
}

AxisDomain nice_domain(double lo, double hi, bool symmetric, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
    throw Error("nice_domain: the range must be finite with lo <= hi");
  if (symmetric) {
    double m = std::max(std::abs(lo), std::abs(hi));
    if (m == 0) m = 1;
    const double step = nice_step(m, std::max(1, target / 2));
    const double top = std::ceil(m / step - 1e-9) * step;
    return {-top, top, step};
  }
  if (hi == lo) {
    const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= d;
    hi += d;
  }
  const double step = nice_step(hi - lo, target);
  return {std::floor(lo / step + 1e-9) * step, std::ceil(hi / step - 1e-9) * step, step};
}

namespace {

std::pair<double, double> range_of(const std::vector<double>& v) {
  if (v.empty()) return {0.0, 0.0};
  const auto [a, b] = std::minmax_element(v.begin(), v.end());
  return {*a, *b};
}

std::string px(double v) {
  return fmt::format("{:.2f}", v);
}

int tick_decimals(double step) {
  return std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
}

}  // namespace

PlotGeometry plot_geometry(const ScatterPlot& plot) {
  if (plot.x.size() != plot.y.size()) throw Error("render_svg: x and y differ in length");
  PlotGeometry g;
  auto [xlo, xhi] = range_of(plot.x);
  auto [ylo, yhi] = range_of(plot.y);
  if (plot.equal_axes) {
    double m = std::max({std::abs(xlo), std::abs(xhi), std::abs(ylo), std::abs(yhi)});
    if (plot.half_box && plot.domain_includes_box) m = std::max(m, *plot.half_box);
    g.x_domain = g.y_domain = nice_domain(-m, m, true);
  } else {
    g.x_domain = plot.x_domain ? *plot.x_domain : nice_domain(xlo, xhi, plot.symmetric_x);
    if (plot.threshold_y)
      ylo = std::min(ylo, *plot.threshold_y), yhi = std::max(yhi, *plot.threshold_y);
    g.y_domain = nice_domain(ylo, yhi, plot.symmetric_y);
  }
  double bottom = plot.height - kPlotMarginBottom;
  double right = plot.width - kPlotMarginRight;
  if (plot.equal_axes) {
    // A square plotting area: equal degrees are equal pixels on both axes.
    const double side = std::min(right - kPlotMarginLeft, bottom - kPlotMarginTop);
    right = kPlotMarginLeft + side;
    bottom = kPlotMarginTop + side;
  }
  g.x = {g.x_domain.lo, g.x_domain.hi, kPlotMarginLeft, right};
  g.y = {g.y_domain.lo, g.y_domain.hi, bottom, kPlotMarginTop};
  return g;
}

std::string render_svg(const ScatterPlot& plot) {
  const PlotGeometry g = plot_geometry(plot);
  const double x0 = g.x.p0, x1 = g.x.p1, y0 = g.y.p0, y1 = g.y.p1;
  const double width = plot.equal_axes ? x1 + kPlotMarginRight : plot.width;
  std::string s = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" role=\"img\" aria-label=\"{2}\">\n",
      px(width), px(plot.height), html_escape(plot.title));
  s += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>\n",
                   px(width), px(plot.height));
  // Grid and tick labels.
  const auto ticks = [](const AxisDomain& d) {
    std::vector<double> t;
    const long k0 = std::lround(d.lo / d.step), k1 = std::lround(d.hi / d.step);
    for (long k = k0; k <= k1; ++k) t.push_back(static_cast<double>(k) * d.step);
    return t;
  };
  for (const double t : ticks(g.x_domain)) {
    const double p = g.x.pixel(t);
    s += fmt::format(
        "<line class=\"grid\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#e0e0e0\"/>"
        "<text class=\"tick\" x=\"{0}\" y=\"{3}\" text-anchor=\"middle\" "
        "font-size=\"11\">{4}</text>\n",
        px(p), px(y1), px(y0), px(y0 + 14), format_fixed(t, tick_decimals(g.x_domain.step)));
  }
  for (const double t : ticks(g.y_domain)) {
    const double p = g.y.pixel(t);
    s += fmt::format(
        "<line class=\"grid\" x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#e0e0e0\"/>"
        "<text class=\"tick\" x=\"{3}\" y=\"{4}\" text-anchor=\"end\" "
        "font-size=\"11\">{5}</text>\n",
        px(x0), px(p), px(x1), px(x0 - 4), px(p + 4),
        format_fixed(t, tick_decimals(g.y_domain.step)));
  }
  // Zero lines: residuals scatter about them.
  if (g.y_domain.lo < 0 && g.y_domain.hi > 0)
    s += fmt::format(
        "<line class=\"zero\" x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#808080\"/>\n",
        px(x0), px(g.y.pixel(0)), px(x1));
  if (plot.equal_axes)
    s += fmt::format(
        "<line class=\"zero\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#808080\"/>\n",
        px(g.x.pixel(0)), px(y0), px(y1));
  s += fmt::format(
      "<rect class=\"frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
      "stroke=\"#404040\"/>\n",
      px(x0), px(y1), px(x1 - x0), px(y0 - y1));
  // After the frame: a box on the domain's edge stays visible.
  if (plot.half_box && *plot.half_box <= std::min(g.x_domain.hi, g.y_domain.hi)) {
    const double h = *plot.half_box;
    s += fmt::format(
        "<rect class=\"fov\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
        "stroke=\"#2ca02c\" stroke-width=\"2\" stroke-dasharray=\"6 4\"/>\n",
        px(g.x.pixel(-h)), px(g.y.pixel(h)), px(g.x.pixel(h) - g.x.pixel(-h)),
        px(g.y.pixel(-h) - g.y.pixel(h)));
  }
  if (plot.threshold_y)
    s += fmt::format(
        "<line class=\"threshold\" x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" "
        "stroke=\"#d62728\" stroke-width=\"2\" stroke-dasharray=\"6 4\"/>\n",
        px(x0), px(g.y.pixel(*plot.threshold_y)), px(x1));
  for (std::size_t i = 0; i < plot.x.size(); ++i) {
    const double cx = g.x.pixel(plot.x[i]), cy = g.y.pixel(plot.y[i]);
    const std::string tip =
        fmt::format("<title>{}: {}, {}</title>",
                    i < plot.labels.size() ? html_escape(plot.labels[i]) : std::to_string(i + 1),
                    format_fixed(plot.x[i], 6), format_fixed(plot.y[i], 6));
    if (i < plot.flagged.size() && plot.flagged[i])
      s += fmt::format(
          "<path class=\"flagged\" data-x=\"{0}\" data-y=\"{1}\" d=\"M{2} {3}L{4} {5}M{2} {5}L{4} "
          "{3}\" "
          "stroke=\"#d62728\" stroke-width=\"2\">{6}</path>\n",
          px(cx), px(cy), px(cx - 4), px(cy - 4), px(cx + 4), px(cy + 4), tip);
    else
      s += fmt::format(
          "<circle class=\"pt\" cx=\"{}\" cy=\"{}\" r=\"3.5\" fill=\"#1f77b4\">{}</circle>\n",
          px(cx), px(cy), tip);
  }
  s += fmt::format(
      "<text class=\"title\" x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\" "
      "font-weight=\"bold\">{}</text>\n",
      px((x0 + x1) / 2), html_escape(plot.title));
  s += fmt::format(
      "<text class=\"xlabel\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" "
      "font-size=\"12\">{}</text>\n",
      px((x0 + x1) / 2), px(plot.height - 8), html_escape(plot.x_label));
  s += fmt::format(
      "<text class=\"ylabel\" x=\"14\" y=\"{0}\" text-anchor=\"middle\" font-size=\"12\" "
      "transform=\"rotate(-90 14 {0})\">{1}</text>\n",
      px((y0 + y1) / 2), html_escape(plot.y_label));
  s += "</svg>\n";
  return s;
}

// ---------------------------------------------------------------- CSV input

namespace {

/// The columns of a CSV by name; a missing one fails at the header.
struct Columns {
  const CsvReader& r;
  std::size_t need(const char* name, const std::string& what) const {
    const auto at = r.find(name);
    if (!at)
      r.fail_header(CsvReader::kNoColumn,
                    std::string("missing column '") + name + "' (" + what + ")");
    return *at;
  }
};

bool flag01(const CsvReader& r, const CsvRow& row, std::size_t col) {
  const std::string& f = row.fields[col];
  if (f == "1") return true;
  if (f == "0") return false;
  r.fail(row, col, "column '" + r.header()[col] + "': expected 0 or 1, got '" + f + "'");
}

/// The number in column `col`, refused (at the cell) outside [lo, hi]: a
/// value beyond any that tcal writes there (1e308 in a residual) would
/// reach the page as inf or nan coordinates and sums.
double number_in(const CsvReader& r, const CsvRow& row, std::size_t col, double lo, double hi) {
  return r.number_in(row, col, lo, hi);
}

std::optional<double> optional_number_in(const CsvReader& r, const CsvRow& row, std::size_t col,
                                         double lo, double hi) {
  if (!r.optional_number(row, col)) return std::nullopt;
  return number_in(r, row, col, lo, hi);
}

// The ranges of what tcal writes (and the sightings reader accepts):
// encoder and display azimuths in [-360, 720], elevations in [-90, 90];
// angle differences in [-180, 180], great-circle angles in [0, 180].
constexpr double kAzLo = -360, kAzHi = 720, kElLo = -90, kElHi = 90, kDiff = 180;
// A normalised residual is a residual over its σ: 10^12 is far beyond any
// fit's, and still prints in a table cell.
constexpr double kMaxNormalized = 1e12;

}  // namespace

std::vector<ResidualRow> read_residuals(std::istream& in, const std::string& source) {
  CsvReader r(in, source);
  const Columns c{r};
  const std::string what = "a residuals CSV of tcal fine --residuals";
  const std::size_t id = c.need("id", what), line = c.need("line", what),
                    az = c.need("residual_az_deg", what), el = c.need("residual_el_deg", what),
                    tot = c.need("residual_deg", what), nrm = c.need("normalized", what),
                    out = c.need("outlier", what);
  const auto enc_az = r.find("encoder_az_deg"), enc_el = r.find("encoder_el_deg");
  std::vector<ResidualRow> rows;
  CsvRow row;
  while (r.next(row)) {
    ResidualRow x;
    x.id = row.fields[id];
    const double l = r.number(row, line);
    if (l < 1 || l != std::floor(l) || l > 1e15)
      r.fail(row, line, "column 'line': expected a line number (1, 2, ...)");
    x.line = static_cast<std::size_t>(l);
    x.az_deg = number_in(r, row, az, -kDiff, kDiff);
    x.el_deg = number_in(r, row, el, -kDiff, kDiff);
    if (r.number(row, tot) < 0)
      r.fail(row, tot, "column 'residual_deg': a total residual cannot be negative");
    x.total_deg = number_in(r, row, tot, 0, kDiff);
    x.normalized = number_in(r, row, nrm, -kMaxNormalized, kMaxNormalized);
    x.outlier = flag01(r, row, out);
    if (enc_az) x.encoder_az_deg = optional_number_in(r, row, *enc_az, kAzLo, kAzHi);
    if (enc_el) x.encoder_el_deg = optional_number_in(r, row, *enc_el, kElLo, kElHi);
    rows.push_back(std::move(x));
  }
  if (rows.empty()) r.fail_header(CsvReader::kNoColumn, "no data rows after the header");
  return rows;
}

void join_encoder_readings(std::vector<ResidualRow>& rows, std::istream& sightings,
                           const std::string& source) {
  CsvReader r(sightings, source);
  const Columns c{r};
  const std::string what = "the sightings the fine calibration read";
  const std::size_t az = c.need("encoder_az_deg", what), el = c.need("encoder_el_deg", what);
  const auto id = r.find("id");
  struct Reading {
    double az, el;
    std::string id;
  };
  std::map<std::size_t, Reading> by_line;
  CsvRow row;
  while (r.next(row))
    by_line[row.line] = {number_in(r, row, az, kAzLo, kAzHi), number_in(r, row, el, kElLo, kElHi),
                         id ? row.fields[*id] : std::string()};
  for (auto& x : rows) {
    const auto it = by_line.find(x.line);
    if (it == by_line.end())
      throw InputError(source, x.line, 0,
                       "no sighting on this line, which the residual '" + x.id +
                           "' names: not the sightings of this fine calibration");
    if (id && it->second.id != x.id)
      throw InputError(source, x.line, 0,
                       "the sighting on this line is '" + it->second.id + "', the residual's is '" +
                           x.id + "': not the sightings of this fine calibration");
    x.encoder_az_deg = it->second.az;
    x.encoder_el_deg = it->second.el;
  }
}

std::vector<VerifyRow> read_verify_table(std::istream& in, const std::string& source) {
  CsvReader r(in, source);
  const Columns c{r};
  const std::string what = "a table of tcal verify --csv";
  const std::size_t id = c.need("id", what);
  const char* names[] = {"ins_heading_deg", "ins_pitch_deg", "ins_roll_deg",  "display_az_deg",
                         "display_el_deg",  "target_az_deg", "target_el_deg", "error_az_deg",
                         "error_el_deg",    "error_deg"};
  std::size_t cols[10];
  for (int k = 0; k < 10; ++k) cols[k] = c.need(names[k], what);
  const std::size_t fov = c.need("in_fov", what), pass = c.need("pass", what);
  std::vector<VerifyRow> rows;
  CsvRow row;
  while (r.next(row)) {
    VerifyRow v;
    v.id = row.fields[id];
    double* dst[] = {&v.heading_deg,    &v.pitch_deg,     &v.roll_deg,      &v.display_az_deg,
                     &v.display_el_deg, &v.target_az_deg, &v.target_el_deg, &v.error_az_deg,
                     &v.error_el_deg,   &v.error_deg};
    // heading like an azimuth, pitch, roll, display and target az/el, the
    // errors: the ranges of the sightings reader and of what verify writes.
    constexpr double lo[10] = {kAzLo, kElLo, -180, kAzLo, kElLo, kAzLo, kElLo, -kDiff, -kDiff, 0};
    constexpr double hi[10] = {kAzHi, kElHi, 180, kAzHi, kElHi, kAzHi, kElHi, kDiff, kDiff, kDiff};
    for (int k = 0; k < 10; ++k) {
      if (k == 9 && r.number(row, cols[k]) < 0)
        r.fail(row, cols[k], "column 'error_deg': a total error cannot be negative");
      *dst[k] = number_in(r, row, cols[k], lo[k], hi[k]);
    }
    v.in_fov = flag01(r, row, fov);
    v.pass = flag01(r, row, pass);
    rows.push_back(std::move(v));
  }
  if (rows.empty()) r.fail_header(CsvReader::kNoColumn, "no data rows after the header");
  return rows;
}

// ------------------------------------------------------------- the document

namespace {

constexpr double kMaxCalibrationNumber = 1e9;

/// Reads the blocks of the calibration file the report shows, failing at
/// the offending key's position.
struct Blocks {
  const json& root;
  const std::string& text;
  const std::string& source;

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    const TextPosition p = text.empty() ? TextPosition{} : key_position(text, key);
    throw InputError(source, p.line, p.column, "'" + key + "': " + message);
  }
  const json* object(const json& parent, const std::string& key) const {
    if (!parent.contains(key)) return nullptr;
    const json& v = parent[key];
    if (!v.is_object()) fail(key, "expected an object");
    return &v;
  }
  std::optional<double> number(const json& parent, const std::string& key) const {
    if (!parent.contains(key) || parent[key].is_null()) return std::nullopt;
    if (!parent[key].is_number()) fail(key, "expected a number, got " + parent[key].dump());
    const double v = parent[key].get<double>();
    // Every number shown is an angle, a σ, metres or seconds: beyond 10^9
    // it is no calibration's, and would print as hundreds of digits or inf.
    if (!(std::abs(v) <= kMaxCalibrationNumber))
      fail(key, fmt::format("{:g} is outside [-{:g}, {:g}]", v, kMaxCalibrationNumber,
                            kMaxCalibrationNumber));
    return v;
  }
  std::optional<std::string> string(const json& parent, const std::string& key) const {
    if (!parent.contains(key)) return std::nullopt;
    if (!parent[key].is_string()) fail(key, "expected a string, got " + parent[key].dump());
    return parent[key].get<std::string>();
  }
  std::vector<std::string> strings(const json& parent, const std::string& key) const {
    std::vector<std::string> v;
    if (!parent.contains(key)) return v;
    if (!parent[key].is_array()) fail(key, "expected an array of strings");
    for (const auto& e : parent[key]) {
      if (!e.is_string()) fail(key, "expected an array of strings, got " + e.dump());
      v.push_back(e.get<std::string>());
    }
    return v;
  }
  Eigen::MatrixXd matrix(const json& parent, const std::string& key, std::size_t n) const {
    const json& m = parent[key];
    if (!m.is_array() || m.size() != n) fail(key, fmt::format("expected a {0}×{0} matrix", n));
    Eigen::MatrixXd out(n, n);
    for (std::size_t i = 0; i < n; ++i) {
      if (!m[i].is_array() || m[i].size() != n)
        fail(key, fmt::format("expected a {0}×{0} matrix", n));
      for (std::size_t k = 0; k < n; ++k) {
        if (!m[i][k].is_number()) fail(key, "expected numbers, got " + m[i][k].dump());
        out(i, k) = m[i][k].get<double>();
      }
    }
    return out;
  }
};

std::string scalar_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return fmt::format("{:.10g}", v.get<double>());
  return v.dump();
}

/// A table of the scalar members of an object (nested objects flattened
/// with '.'; arrays of scalars joined).
void flatten(const json& j, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>& out) {
  for (const auto& [k, v] : j.items()) {
    const std::string name = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) {
      flatten(v, name, out);
    } else if (v.is_array()) {
      std::string s;
      for (const auto& e : v)
        s += (s.empty() ? "" : ", ") + (e.is_structured() ? e.dump() : scalar_text(e));
      out.emplace_back(name, s);
    } else {
      out.emplace_back(name, scalar_text(v));
    }
  }
}

std::string key_value_table(const std::vector<std::pair<std::string, std::string>>& rows,
                            const std::string& cls) {
  std::string s = "<table class=\"" + cls + "\">\n";
  for (const auto& [k, v] : rows)
    s += "<tr><th>" + html_escape(k) + "</th><td>" + html_escape(v) + "</td></tr>\n";
  return s + "</table>\n";
}

std::string deg(double v, int decimals = 6) {
  return format_fixed(v, decimals);
}

std::string arcsec(double v_deg) {
  return fmt::format("{:.2f}″", v_deg * 3600.0);
}

double wrap360(double a) {
  double w = std::fmod(a, 360.0);
  if (w < 0) w += 360.0;
  return w;
}

constexpr const char* kStyle = R"(
body{font-family:"DejaVu Sans",Arial,sans-serif;margin:24px;color:#202020;max-width:1180px}
h1{font-size:22px;margin:0 0 6px}h2{font-size:17px;border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:26px}
table{border-collapse:collapse;margin:6px 0;font-size:13px}
th,td{border:1px solid #d0d0d0;padding:3px 7px;text-align:left}
td.num{text-align:right;font-family:"DejaVu Sans Mono",monospace}
th{background:#f3f3f3}
.pass{color:#1a7f1a;font-weight:bold}.fail{color:#c00000;font-weight:bold}
tr.fail td{background:#fde8e8}
.warn{background:#fff4d6;border-left:4px solid #e0a000;padding:4px 8px;margin:4px 0}
.note{color:#606060;font-size:13px}
.plots{display:flex;flex-wrap:wrap;gap:10px}
.plot{border:1px solid #ddd}
.verdict{font-size:15px;margin:8px 0}
)";

}  // namespace

nlohmann::json read_in_service(std::istream& in, const std::string& source) {
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  // One object: a check's --json (indented over many lines).
  const nlohmann::json whole = nlohmann::json::parse(text, nullptr, false);
  if (!whole.is_discarded()) {
    if (!whole.is_object()) throw InputError(source, 1, 1, "expected a check's JSON object");
    return whole;
  }
  nlohmann::json events = nlohmann::json::array();
  std::istringstream lines(text);
  std::string line;
  std::size_t n = 0;
  while (std::getline(lines, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const nlohmann::json e = nlohmann::json::parse(line, nullptr, false);
    if (e.is_discarded() || !e.is_object() || !e.contains("event"))
      throw InputError(source, n, 1,
                       "expected a JSON object with an 'event' (tcal monitor's lines)");
    events.push_back(e);
  }
  if (events.empty()) throw InputError(source, 0, 0, "no check result and no monitor events");
  return events;
}

namespace {

/// The report's "In service" section of a check or a monitor run.
std::string in_service_section(const nlohmann::json& j, const std::string& source,
                               std::vector<std::string>& warnings) {
  auto num = [](const nlohmann::json& o, const char* k) {
    return o.contains(k) && o[k].is_number() ? o[k].get<double>() : std::nan("");
  };
  auto moved = [&](const nlohmann::json& m) -> std::string {
    if (!m.is_object()) return "no parameter moved";
    return fmt::format("moved most: {} by {:+.6f} ± {:.6f} {} (z = {:+.2f})",
                       html_escape(m.value("name", "?")), num(m, "moved"), num(m, "sigma"),
                       html_escape(m.value("unit", "")), num(m, "z"));
  };
  std::string body = "<h2 id=\"in-service\">In service</h2>\n";
  if (j.is_object()) {  // tcal check
    const nlohmann::json t = j.value("test", nlohmann::json::object());
    const bool holds = j.value("verdict", "") == "holds";
    body += fmt::format(
        "<p class=\"verdict\">Check ({}): <span class=\"{}\">{}</span>; {} = {:.4g} against the "
        "threshold {:.4g} at {:g} % (p = {:.4g}); {}.</p>\n",
        html_escape(source), holds ? "pass" : "fail", holds ? "HOLDS" : "RECALIBRATE",
        html_escape(t.value("statistic", "chi2")), num(t, "value"), num(t, "threshold"),
        100 * num(t, "level"), num(t, "p_value"), moved(j.value("moved_most", nlohmann::json())));
    if (!holds) warnings.push_back("the check rejects the calibration: recalibrate");
    ScatterPlot p;
    p.title = "check: squared normalised residual per sighting";
    p.x_label = "sighting (in order)";
    p.y_label = "d² (χ²₂ when the calibration holds)";
    for (const auto& r : j.value("residuals", nlohmann::json::array())) {
      p.x.push_back(static_cast<double>(p.x.size() + 1));
      p.y.push_back(num(r, "normalized2"));
      p.labels.push_back(r.value("id", ""));
    }
    if (!p.x.empty()) body += "<div class=\"plots\">\n" + render_svg(p) + "</div>\n";
    return body;
  }
  // tcal monitor: its events.
  const nlohmann::json* summary = nullptr;
  ScatterPlot score, stat;
  score.title = "monitor: score per sighting";
  score.x_label = stat.x_label = "sighting (in order)";
  score.y_label = "score (Exp(1) in control)";
  stat.title = "monitor: CUSUM and its threshold";
  stat.y_label = "CUSUM statistic";
  std::size_t alarms = 0;
  for (const auto& e : j) {
    const std::string ev = e.value("event", "");
    if (ev == "summary") summary = &e;
    if (ev == "alarm") ++alarms;
    if (ev == "sighting" || ev == "alarm") {
      const double x = num(e, "index");
      if (ev == "sighting") {
        score.x.push_back(x);
        score.y.push_back(num(e, "score"));
        score.labels.push_back(e.value("id", ""));
      }
      stat.x.push_back(x);
      stat.y.push_back(num(e, "statistic"));
      stat.labels.push_back(e.value("id", ""));
      stat.flagged.push_back(ev == "alarm");
      if (e.contains("threshold")) stat.threshold_y = num(e, "threshold");
    }
  }
  if (summary) {
    const nlohmann::json d = summary->value("detector", nlohmann::json::object());
    const nlohmann::json est = summary->value("estimate", nlohmann::json::object());
    const bool ok = summary->value("alarms", 0) == 0;
    body += fmt::format(
        "<p class=\"verdict\">Monitor ({}): <span class=\"{}\">{}</span> over {} sightings; "
        "CUSUM threshold {:.3f} (ARL₀ {:g}, k {:g}); last window of {}: {}.</p>\n",
        html_escape(source), ok ? "pass" : "fail",
        ok ? "NO ALARM" : fmt::format("{} ALARM(S)", summary->value("alarms", 0)),
        summary->value("sightings", 0), num(d, "threshold"), num(d, "arl0"), num(d, "k"),
        est.value("window", 0), moved(est.value("moved_most", nlohmann::json())));
    if (!ok) warnings.push_back("the monitor raised an alarm: the calibration moved");
    if (!stat.threshold_y && d.contains("threshold")) stat.threshold_y = num(d, "threshold");
  } else {
    body +=
        fmt::format("<p>Monitor ({}): {} alarm(s); no summary line (the run did not end).</p>\n",
                    html_escape(source), alarms);
  }
  if (!stat.x.empty()) {
    body += "<div class=\"plots\">\n";
    if (!score.x.empty()) body += render_svg(score);
    body += render_svg(stat) + "</div>\n";
    if (score.x.empty())
      body +=
          "<p class=\"note\">Per-sighting plots need the run's sighting events "
          "(<code>tcal monitor --residuals</code>); the alarms alone are shown.</p>\n";
  }
  return body;
}

}  // namespace

std::string render_report(const ReportInput& in, const std::string& calibration_text) {
  const Calibration& cal = in.calibration;
  const json& x = cal.extra;
  const Blocks b{x, calibration_text, in.calibration_source};
  std::vector<std::string> warnings;
  std::string body;

  // --- calibration: angles, T_i_t, latency, lever arm
  const EulerRad e = matrix_to_euler(cal.T_i_t);
  std::optional<double> sig[3];
  const json* unc = b.object(x, "uncertainty");
  if (unc) {
    if (const json* as = b.object(*unc, "angles_sigma_deg")) {
      sig[0] = b.number(*as, "alpha");
      sig[1] = b.number(*as, "beta");
      sig[2] = b.number(*as, "gamma");
    }
  }
  body += "<h2 id=\"calibration\">Calibration</h2>\n";
  body += fmt::format(
      "<p>{} calibration, <code>T_i_t</code> (v_t = T_i_t v_i) as the angles of eq. 3:</p>\n",
      html_escape(to_string(cal.kind)));
  body +=
      "<table class=\"angles\"><tr><th>angle</th><th>value, deg</th><th>σ, deg</th><th>σ, "
      "arcsec</th></tr>\n";
  const double ang[3] = {rad_to_deg(e.alpha_rad), rad_to_deg(e.beta_rad), rad_to_deg(e.gamma_rad)};
  const char* names[3] = {"α (about z)", "β (about x)", "γ (about y)"};
  for (int k = 0; k < 3; ++k)
    body += fmt::format(
        "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td "
        "class=\"num\">{}</td></tr>\n",
        names[k], deg(ang[k]), sig[k] ? deg(*sig[k]) : "—", sig[k] ? arcsec(*sig[k]) : "—");
  body += "</table>\n<table class=\"matrix\"><tr><th colspan=\"3\">T_i_t</th></tr>\n";
  for (int i = 0; i < 3; ++i)
    body += fmt::format(
        "<tr><td class=\"num\">{:.12f}</td><td class=\"num\">{:.12f}</td><td "
        "class=\"num\">{:.12f}</td></tr>\n",
        cal.T_i_t(i, 0), cal.T_i_t(i, 1), cal.T_i_t(i, 2));
  body += "</table>\n";
  if (cal.kind == CalibrationKind::coarse)
    body += fmt::format(
        "<p>Coarse offsets: ΔP = {}°, ΔR = {}° (the heading offset is not known to a coarse "
        "calibration).</p>\n",
        deg(cal.delta_pitch_deg), deg(cal.delta_roll_deg));
  if (cal.latency_s != 0 || cal.latency_sigma_s)
    body +=
        fmt::format("<p>Latency (INS − turntable): {:.6f} s{}</p>\n", cal.latency_s,
                    cal.latency_sigma_s ? fmt::format(" ± {:.6f} s", *cal.latency_sigma_s) : "");
  if (!cal.lever_arm_i_m.isZero() || cal.lever_arm_sigma_m)
    body += fmt::format("<p>Lever arm (frame i): {:.4f}, {:.4f}, {:.4f} m{}</p>\n",
                        cal.lever_arm_i_m.x(), cal.lever_arm_i_m.y(), cal.lever_arm_i_m.z(),
                        cal.lever_arm_sigma_m
                            ? fmt::format(" ± {:.4f}, {:.4f}, {:.4f} m", cal.lever_arm_sigma_m->x(),
                                          cal.lever_arm_sigma_m->y(), cal.lever_arm_sigma_m->z())
                            : "");
  if (unc) {
    if (const auto p = b.number(*unc, "predicted_pointing_sigma_deg")) {
      std::string where;
      if (const json* dom = b.object(*unc, "predicted_pointing_domain")) {
        // Left out, not refused, when it is not two finite numbers each.
        const auto pair = [&](const char* key) -> const json* {
          const json* a = dom->contains(key) ? &(*dom)[key] : nullptr;
          const bool ok = a && a->is_array() && a->size() == 2 && (*a)[0].is_number() &&
                          (*a)[1].is_number() && std::isfinite((*a)[0].get<double>()) &&
                          std::isfinite((*a)[1].get<double>());
          return ok ? a : nullptr;
        };
        const json *el = pair("elevation_deg"), *az = pair("azimuth_deg");
        if (el && az)
          where = " " + pointing_domain_text((*el)[0].get<double>(), (*el)[1].get<double>(),
                                             (*az)[0].get<double>(), (*az)[1].get<double>());
      }
      body += fmt::format(
          "<p>Predicted pointing error of the calibration (1σ): <b>{}°</b> ({}){}.</p>\n", deg(*p),
          arcsec(*p), html_escape(where));
    }
  }

  // --- parameters with σ
  body += "<h2 id=\"parameters\">Parameters and mount terms</h2>\n";
  if (const json* ps = b.object(x, "parameters")) {
    body +=
        "<table "
        "class=\"parameters\"><tr><th>block</th><th>name</th><th>value</th><th>σ</th><th>unit</th>"
        "<th>fitted</th><th>|value|/σ</th></tr>\n";
    for (const auto& [block, members] : ps->items()) {
      if (!members.is_object()) b.fail(block, "expected an object of parameters");
      for (const auto& [name, p] : members.items()) {
        if (!p.is_object()) b.fail(name, "expected an object with value, sigma, unit, fitted");
        const auto value = b.number(p, "value");
        if (!value) b.fail(name, "missing 'value'");
        const auto sigma = b.number(p, "sigma");
        const auto unit = b.string(p, "unit").value_or("");
        if (p.contains("fitted") && !p["fitted"].is_boolean())
          b.fail("fitted", "expected true or false");
        const bool fitted = p.value("fitted", true);
        body += fmt::format(
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{:.8g}</td><td "
            "class=\"num\">{}</td><td>{}</td>"
            "<td>{}</td><td class=\"num\">{}</td></tr>\n",
            html_escape(block), html_escape(name), *value,
            sigma ? fmt::format("{:.3g}", *sigma) : "—", html_escape(unit),
            fitted ? "yes" : "fixed",
            sigma && *sigma > 0 ? fmt::format("{:.1f}", std::abs(*value) / *sigma) : "—");
      }
    }
    body += "</table>\n";
  }
  {
    std::string terms;
    for (const auto& d : kMountTermTable) {
      const double v = cal.mount[d.id];
      if (v != 0)
        terms +=
            fmt::format("<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>\n",
                        html_escape(d.name), deg(rad_to_deg(v)), arcsec(rad_to_deg(v)));
    }
    body +=
        terms.empty()
            ? "<p>Mount model: ideal (no axis terms).</p>\n"
            : "<table class=\"mount\"><tr><th>mount term</th><th>deg</th><th>arcsec</th></tr>\n" +
                  terms + "</table>\n";
  }

  // --- correlations
  if (const json* co = b.object(x, "correlation")) {
    const auto params = b.strings(*co, "parameters");
    if (!params.empty()) {
      const Eigen::MatrixXd m = b.matrix(*co, "matrix", params.size());
      body +=
          "<h2 id=\"correlation\">Correlations of the fitted parameters</h2>\n<table "
          "class=\"correlation\"><tr><th></th>";
      for (const auto& p : params) body += "<th>" + html_escape(p) + "</th>";
      body += "</tr>\n";
      double worst = 0;
      std::string worst_pair;
      for (std::size_t i = 0; i < params.size(); ++i) {
        body += "<tr><th>" + html_escape(params[i]) + "</th>";
        for (std::size_t k = 0; k < params.size(); ++k) {
          const double r = m(i, k);
          const double a = std::min(1.0, std::abs(r));
          // Shade by |r|: a strong correlation stands out.
          const int shade = static_cast<int>(std::lround(255 - 130 * (i == k ? 0.0 : a)));
          body += fmt::format(
              "<td class=\"num\" style=\"background:rgb(255,{0},{0})\">{1:+.3f}</td>", shade, r);
          if (i < k && a > worst) {
            worst = a;
            worst_pair = params[i] + " and " + params[k];
          }
        }
        body += "</tr>\n";
      }
      body += "</table>\n";
      if (worst > 0.95)
        warnings.push_back(
            fmt::format("{} are correlated at |r| = {:.3f}: the data hardly tell them apart",
                        worst_pair, worst));
    }
  }

  // --- fit
  const json* fit = b.object(x, "fit");
  std::vector<std::string> excluded_ids;
  if (fit) {
    body += "<h2 id=\"fit\">Fit</h2>\n";
    std::vector<std::pair<std::string, std::string>> rows;
    for (const char* k : {"method", "robust", "sightings", "used", "excluded_count",
                          "rms_residual_deg", "held_out_rms_deg", "chi2", "dof", "reduced_chi2"})
      if (fit->contains(k)) {
        if ((*fit)[k].is_structured()) b.fail(k, "expected a number, string or boolean");
        rows.emplace_back(k, scalar_text((*fit)[k]));
      }
    if (const json* st = b.object(*fit, "status")) {
      std::vector<std::pair<std::string, std::string>> srows;
      flatten(*st, "status", srows);
      rows.insert(rows.end(), srows.begin(), srows.end());
      if (st->contains("converged") && (*st)["converged"] == false)
        warnings.push_back("the solver did not converge: " + st->value("message", std::string()));
    }
    const auto terms = b.strings(*fit, "terms_fitted");
    std::string t;
    for (const auto& s : terms) t += (t.empty() ? "" : ", ") + s;
    rows.emplace_back("terms_fitted", t.empty() ? "none" : t);
    body += key_value_table(rows, "fit");
    for (const auto& w : b.strings(*fit, "warnings")) warnings.push_back(w);
    excluded_ids = b.strings(*fit, "excluded");
    if (const json* mr = b.object(*fit, "model_review")) {
      std::vector<std::pair<std::string, std::string>> mrows;
      flatten(*mr, "", mrows);
      body +=
          "<details><summary>model review: " + html_escape(mr->value("chosen", std::string("?"))) +
          "</summary>\n" + key_value_table(mrows, "model-review") + "</details>\n";
    }
    const auto log = b.strings(*fit, "term_selection");
    if (!log.empty()) {
      body += "<details><summary>term selection</summary><ul class=\"terms\">\n";
      for (const auto& l : log) body += "<li>" + html_escape(l) + "</li>\n";
      body += "</ul></details>\n";
    }
  }
  if (const json* nm = b.object(x, "noise_model")) {
    std::vector<std::pair<std::string, std::string>> rows;
    flatten(*nm, "", rows);
    body += "<h3>Noise model used (1σ)</h3>\n" + key_value_table(rows, "noise");
    if (const json* ne = b.object(x, "noise_estimation")) {
      std::vector<std::pair<std::string, std::string>> erows;
      flatten(*ne, "", erows);
      body += "<details><summary>noise estimation</summary>\n" +
              key_value_table(erows, "noise-estimation") + "</details>\n";
    }
  }
  if (const json* co = b.object(x, "coarse")) {
    std::vector<std::pair<std::string, std::string>> rows;
    flatten(*co, "", rows);
    body += "<h3>Coarse calibration</h3>\n" + key_value_table(rows, "coarse");
  }

  // --- residuals
  if (in.residuals) {
    const auto& rs = *in.residuals;
    body += "<h2 id=\"residuals\">Residuals of the fine calibration</h2>\n";
    body += fmt::format(
        "<p class=\"note\">{} sightings from {}; crosses are the excluded sightings.</p>\n",
        rs.size(), html_escape(in.residuals_source));
    if (fit && fit->contains("sightings") && (*fit)["sightings"].is_number() &&
        (*fit)["sightings"].get<double>() != static_cast<double>(rs.size()))
      warnings.push_back(
          fmt::format("the residuals file has {} rows, the calibration was fitted on {} sightings: "
                      "not the residuals of this calibration?",
                      rs.size(), scalar_text((*fit)["sightings"])));
    ScatterPlot fov;
    fov.title = "residuals in the field of view";
    fov.x_label = "ΔA·cos E, deg";
    fov.y_label = "ΔE, deg";
    fov.equal_axes = true;
    fov.half_box = in.fov_deg / 2;
    // Residuals are a small fraction of the field: scaled to the data.
    fov.domain_includes_box = false;
    fov.width = fov.height = 340;
    bool have_encoder = true;
    for (const auto& r : rs) {
      fov.x.push_back(r.az_deg);
      fov.y.push_back(r.el_deg);
      fov.labels.push_back(r.id);
      fov.flagged.push_back(r.outlier);
      have_encoder = have_encoder && r.encoder_az_deg && r.encoder_el_deg;
    }
    body += "<div class=\"plots\">\n";
    if (have_encoder) {
      const auto make = [&](bool vs_az, bool el_residual) {
        ScatterPlot p;
        p.title = std::string(el_residual ? "ΔE" : "ΔA·cos E") + " vs " +
                  (vs_az ? "azimuth" : "elevation");
        p.x_label = vs_az ? "encoder azimuth, deg" : "encoder elevation, deg";
        p.y_label = std::string(el_residual ? "ΔE" : "ΔA·cos E") + ", deg";
        p.symmetric_y = true;
        if (vs_az) p.x_domain = AxisDomain{0, 360, 45};
        for (const auto& r : rs) {
          p.x.push_back(vs_az ? wrap360(*r.encoder_az_deg) : *r.encoder_el_deg);
          p.y.push_back(el_residual ? r.el_deg : r.az_deg);
          p.labels.push_back(r.id);
          p.flagged.push_back(r.outlier);
        }
        return render_svg(p);
      };
      body += make(true, false) + make(true, true) + make(false, false) + make(false, true);
    }
    body += render_svg(fov) + "</div>\n";
    if (!have_encoder)
      body +=
          "<p class=\"note\">No encoder readings for the residuals: give the sightings "
          "(<code>--sightings</code>) "
          "for the plots against azimuth and elevation.</p>\n";
    std::string ex;
    std::size_t n_out = 0;
    for (const auto& r : rs)
      if (r.outlier) {
        ++n_out;
        ex += fmt::format(
            "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td "
            "class=\"num\">{}</td>"
            "<td class=\"num\">{}</td><td class=\"num\">{:.2f}</td></tr>\n",
            html_escape(r.id), r.line, deg(r.az_deg), deg(r.el_deg), deg(r.total_deg),
            r.normalized);
      }
    body += "<h3 id=\"excluded\">Excluded sightings</h3>\n";
    body += n_out == 0 ? "<p>None.</p>\n"
                       : "<table class=\"excluded\"><tr><th>id</th><th>line</th><th>ΔA·cos E, "
                         "deg</th><th>ΔE, deg</th>"
                         "<th>total, deg</th><th>normalized</th></tr>\n" +
                             ex + "</table>\n";
    std::string all;
    for (const auto& r : rs)
      all += fmt::format(
          "<tr{}><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td "
          "class=\"num\">{}</td>"
          "<td class=\"num\">{}</td><td class=\"num\">{:.2f}</td></tr>\n",
          r.outlier ? " class=\"fail\"" : "", html_escape(r.id), r.line, deg(r.az_deg),
          deg(r.el_deg), deg(r.total_deg), r.normalized);
    body +=
        "<details><summary>every residual</summary><table "
        "class=\"residuals\"><tr><th>id</th><th>line</th>"
        "<th>ΔA·cos E, deg</th><th>ΔE, deg</th><th>total, deg</th><th>normalized</th></tr>\n" +
        all + "</table></details>\n";
  } else if (!excluded_ids.empty()) {
    body += "<h3 id=\"excluded\">Excluded sightings</h3>\n<ul class=\"excluded\">";
    for (const auto& id : excluded_ids) body += "<li>" + html_escape(id) + "</li>";
    body += "</ul>\n";
  }

  // --- verification
  std::string verdict;
  if (in.verify) {
    const auto& vs = *in.verify;
    double sum2 = 0, worst = 0;
    std::size_t passed = 0, inside = 0;
    ScatterPlot p;
    p.title = "verification errors in the field of view";
    p.x_label = "error A·cos E, deg";
    p.y_label = "error E, deg";
    p.equal_axes = true;
    p.half_box = in.fov_deg / 2;
    p.width = p.height = 340;
    std::string rows;
    for (const auto& v : vs) {
      sum2 += v.error_deg * v.error_deg;
      worst = std::max(worst, v.error_deg);
      passed += v.pass;
      inside += v.in_fov;
      p.x.push_back(v.error_az_deg * std::cos(deg_to_rad(v.target_el_deg)));
      p.y.push_back(v.error_el_deg);
      p.labels.push_back(v.id);
      p.flagged.push_back(!v.pass);
      rows += fmt::format(
          "<tr{}><td>{}</td><td class=\"num\">{:.3f}</td><td class=\"num\">{:.3f}</td><td "
          "class=\"num\">{:.3f}</td>"
          "<td class=\"num\">{:.4f}</td><td class=\"num\">{:.4f}</td><td "
          "class=\"num\">{:.4f}</td><td class=\"num\">{:.4f}</td>"
          "<td class=\"num\">{:+.4f}</td><td class=\"num\">{:+.4f}</td><td "
          "class=\"num\">{:.4f}</td><td>{}</td><td>{}</td></tr>\n",
          v.pass ? "" : " class=\"fail\"", html_escape(v.id), v.heading_deg, v.pitch_deg,
          v.roll_deg, v.display_az_deg, v.display_el_deg, v.target_az_deg, v.target_el_deg,
          v.error_az_deg, v.error_el_deg, v.error_deg, v.in_fov ? "yes" : "no",
          v.pass ? "<span class=\"pass\">pass</span>" : "<span class=\"fail\">FAIL</span>");
    }
    const bool ok = passed == vs.size();
    const double n = static_cast<double>(vs.size());
    verdict = fmt::format(
        "<p class=\"verdict\">Verification ({}): <span class=\"{}\">{}</span>, {} of {} rows pass; "
        "RMS error {:.4f}°, max {:.4f}°, {:.1f}% in the field of view.</p>\n",
        html_escape(in.verify_source), ok ? "pass" : "fail", ok ? "PASS" : "FAIL", passed,
        vs.size(), std::sqrt(sum2 / n), worst, 100.0 * inside / n);
    if (!ok)
      warnings.push_back(
          fmt::format("the verification fails on {} of {} rows", vs.size() - passed, vs.size()));
    body += "<h2 id=\"verification\">Verification (paper Table 1)</h2>\n" + verdict;
    // The same errors scaled to the data: within the field they are a dot.
    ScatterPlot zoom = p;
    zoom.title = "verification errors (scaled to the data)";
    zoom.domain_includes_box = false;
    body += "<div class=\"plots\">\n" + render_svg(p) + render_svg(zoom) + "</div>\n";
    body +=
        "<table class=\"verify\"><tr><th>id</th><th>H</th><th>P</th><th>R</th><th>display "
        "A</th><th>display E</th>"
        "<th>true A</th><th>true E</th><th>ΔA</th><th>ΔE</th><th>total</th><th>in "
        "FOV</th><th>result</th></tr>\n" +
        rows + "</table>\n";
  }

  if (in.in_service) body += in_service_section(*in.in_service, in.in_service_source, warnings);

  // --- provenance
  body += "<h2 id=\"provenance\">Provenance</h2>\n";
  {
    std::vector<std::pair<std::string, std::string>> rows;
    if (const json* pv = b.object(x, "provenance")) flatten(*pv, "", rows);
    rows.emplace_back("calibration file", in.calibration_source);
    if (in.residuals) rows.emplace_back("residuals file", in.residuals_source);
    if (in.verify) rows.emplace_back("verification table", in.verify_source);
    if (in.in_service) rows.emplace_back("in-service run", in.in_service_source);
    rows.emplace_back("report", std::string("tcal ") + kVersion + ", " +
                                    (in.time_utc.empty() ? utc_now_iso8601() : in.time_utc));
    body += key_value_table(rows, "provenance");
  }

  // --- warnings go first: what needs a look.
  std::string head = "<h2 id=\"warnings\">Warnings</h2>\n";
  if (warnings.empty()) head += "<p>None.</p>\n";
  for (const auto& w : warnings) head += "<div class=\"warn\">" + html_escape(w) + "</div>\n";

  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src "
         "'unsafe-inline'; img-src data:\">\n"
         "<title>tcal calibration report: " +
         html_escape(in.calibration_source) + "</title>\n<style>" + kStyle +
         "</style>\n</head>\n<body>\n" + "<h1>tcal calibration report</h1>\n<p class=\"note\">" +
         html_escape(in.calibration_source) + " — " + html_escape(to_string(cal.kind)) +
         " calibration</p>\n" + verdict + head + body + "</body>\n</html>\n";
}

}  // namespace tcal
