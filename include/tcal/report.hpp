#pragma once
/// @file report.hpp
/// The calibration report (`tcal report`): one self-contained HTML file with
/// inline SVG plots (no network, no script) that shows a calibration the way
/// an engineer judges it: the angles of eq. 3 and the mount terms with their
/// σ, the correlations, the fit summary and warnings, the residuals of the
/// fine calibration against azimuth, against elevation and in the tracker's
/// field of view, the excluded sightings, the verification table (paper
/// Table 1) with its pass/fail, and the provenance.
///
/// Conventions: every angle in degrees, as the files give them. A residual
/// in azimuth is the tangent-plane one (ΔA × cos E), as `tcal fine
/// --residuals` writes it; the azimuth and elevation the residuals are
/// plotted against are the encoder readings of the sighting. SVG user units
/// are CSS pixels; y grows downwards.

#include <cstddef>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tcal/calibration.hpp"

namespace tcal {

/// `text` with &, <, >, " and ' replaced by character references, safe in
/// element content and in quoted attribute values.
std::string html_escape(std::string_view text);

/// The affine map of a plot axis: the value `v0` is drawn at pixel `p0` and
/// `v1` at `p1`, so pixel(v) = p0 + (v − v0)(p1 − p0)/(v1 − v0) exactly
/// (p1 < p0 for a y axis, whose pixels grow downwards).
struct AxisScale {
  double v0 = 0, v1 = 1, p0 = 0, p1 = 1;
  double pixel(double v) const { return p0 + (v - v0) * (p1 - p0) / (v1 - v0); }
};

/// A "nice" tick step for a span to be cut into about `target` intervals:
/// 1, 2 or 5 times a power of ten, the smallest such step giving at most
/// `target` intervals. `span` must be positive and finite.
double nice_step(double span, int target = 5);

/// The axis domain drawn for data in [lo, hi]: widened outwards to multiples
/// of nice_step(hi − lo); a degenerate range (hi == lo) becomes ±1 step
/// around it (±1 for 0). With `symmetric`, the domain is [−m, m] for
/// m the nicely rounded max(|lo|, |hi|), so that zero sits in the middle.
struct AxisDomain {
  double lo = 0, hi = 1, step = 1;
};
AxisDomain nice_domain(double lo, double hi, bool symmetric = false, int target = 5);

/// One scatter plot as inline SVG.
struct ScatterPlot {
  std::string title, x_label, y_label;
  /// The data; `labels[i]` (the sighting id, escaped) is the tooltip of
  /// point i, `flagged[i]` draws it as an excluded sighting (a cross).
  std::vector<double> x, y;
  std::vector<std::string> labels;
  std::vector<bool> flagged;
  /// Fixed x domain (e.g. azimuth 0–360 every 45°); otherwise nice_domain().
  std::optional<AxisDomain> x_domain;
  bool symmetric_x = false, symmetric_y = false;
  /// The same scale on both axes (the field of view): a square plot whose
  /// domain is the larger of the two.
  bool equal_axes = false;
  /// Draw a dashed box of ±half_box on both axes (half the field of view).
  std::optional<double> half_box;
  /// Widen the domain to show the whole box; otherwise the domain follows
  /// the data and the box is drawn only when it fits in it.
  bool domain_includes_box = true;
  /// A dashed horizontal line at this y (a detector's threshold), the y
  /// domain widened to show it.
  std::optional<double> threshold_y;
  double width = 520, height = 300;
};

/// Geometry of a drawn plot: the axes' maps, for tests and for callers that
/// add marks.
struct PlotGeometry {
  AxisScale x, y;
  AxisDomain x_domain, y_domain;
};
/// The margins (pixels) around the plotting area of every plot.
inline constexpr double kPlotMarginLeft = 64, kPlotMarginRight = 16, kPlotMarginTop = 28,
                        kPlotMarginBottom = 44;

/// The axes' maps of a plot: x from kPlotMarginLeft to width − kPlotMarginRight,
/// y from height − kPlotMarginBottom (lo) up to kPlotMarginTop (hi).
PlotGeometry plot_geometry(const ScatterPlot& plot);
/// The plot as an `<svg>` element. Each data point is a `<circle
/// class="pt" cx=… cy=…>` (or a `<path class="flagged">` cross centred at
/// data-x, data-y attributes for a flagged one), with coordinates printed to
/// 0.01 px, and a `<title>` tooltip.
std::string render_svg(const ScatterPlot& plot);

/// One row of the residuals CSV of `tcal fine --residuals`
/// (write_residuals_csv in calibration_file.hpp).
struct ResidualRow {
  std::string id;
  std::size_t line = 0;  ///< the sighting's line in the fine calibration's input
  double az_deg = 0, el_deg = 0, total_deg = 0, normalized = 0;
  bool outlier = false;
  /// The sighting's encoder readings, from the residuals CSV's own
  /// `encoder_az_deg`, `encoder_el_deg` columns or joined from the sightings.
  std::optional<double> encoder_az_deg, encoder_el_deg;
};
/// Reads the residuals CSV: columns id, line, residual_az_deg,
/// residual_el_deg, residual_deg, normalized, outlier (in any order; others
/// ignored; encoder_az_deg and encoder_el_deg used when present). Throws
/// InputError at the file, line and column of a missing column or a bad cell.
std::vector<ResidualRow> read_residuals(std::istream& in, const std::string& source);

/// Fills the encoder readings of `rows` from a sightings CSV (SPEC 3): the
/// row whose line number is the residual's `line`; where the sightings have
/// an `id` column it must agree with the residual's id. Throws InputError
/// for a missing column, a line that is no data row, or an id that differs.
void join_encoder_readings(std::vector<ResidualRow>& rows, std::istream& sightings,
                           const std::string& source);

/// One row of the verification table of `tcal verify --csv`.
struct VerifyRow {
  std::string id;
  double heading_deg = 0, pitch_deg = 0, roll_deg = 0;
  double display_az_deg = 0, display_el_deg = 0, target_az_deg = 0, target_el_deg = 0;
  double error_az_deg = 0, error_el_deg = 0, error_deg = 0;
  bool in_fov = false, pass = false;
};
/// Reads the table of `tcal verify --csv` (its 13 columns, in any order).
/// Throws InputError at the file, line and column of a missing column or a
/// bad cell, and for a table without rows.
std::vector<VerifyRow> read_verify_table(std::istream& in, const std::string& source);

/// Reads a check's JSON (one object) or a monitor's JSON lines (an array of
/// its events, each line one object). Throws InputError at the file and
/// line of a line that is not a JSON object, or of an empty input.
nlohmann::json read_in_service(std::istream& in, const std::string& source);

/// What the report shows.
struct ReportInput {
  Calibration calibration;
  std::string calibration_source;  ///< the path, as shown in the report
  std::optional<std::vector<ResidualRow>> residuals;
  std::string residuals_source;
  std::optional<std::vector<VerifyRow>> verify;
  std::string verify_source;
  /// A run of `tcal check --json` (an object) or of `tcal monitor` (its JSON
  /// lines, as an array of events, `--residuals` for the per-sighting
  /// plots): the report's "In service" section.
  std::optional<nlohmann::json> in_service;
  std::string in_service_source;
  /// The tracker's field of view (deg) for the boxes of the field-of-view plots.
  double fov_deg = 1.0;
  /// Time shown as the report's creation (ISO 8601); the current time when empty.
  std::string time_utc;
};

/// The whole report as one HTML5 document. Every text from the inputs is
/// escaped. Throws InputError naming `calibration_source` and the key's
/// line and column when a block of the calibration file that the report
/// reads (`parameters`, `correlation`, `uncertainty`, `fit`, `noise_model`,
/// `provenance`) does not have the documented shape; `calibration_text` is
/// the file's text, used for those positions (may be empty).
std::string render_report(const ReportInput& in, const std::string& calibration_text = {});

}  // namespace tcal
