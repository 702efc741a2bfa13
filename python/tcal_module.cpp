// tcal._tcal: the Python bindings of SPEC 5.5 (pybind11), over the public
// headers only. Conventions as in the library: degrees at every interface,
// frames as in SPEC 1 (T_i_t passive, v_t = T_i_t v_i). Every array argument
// is anything numpy.asarray takes; arrays broadcast against each other as in
// numpy and the results have the broadcast shape. tcal's exceptions become
// tcal.InputError / tcal.ModelError (both tcal.Error, a RuntimeError) with
// the same messages as the command line prints after "tcal: error: ".
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/campaign.hpp"
#include "tcal/celestial.hpp"
#include "tcal/check.hpp"
#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/fine_request.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/json_file.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/monitor.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/number.hpp"
#include "tcal/pointing.hpp"
#include "tcal/rotation.hpp"
#include "tcal/sha256.hpp"
#include "tcal/sightings.hpp"
#include "tcal/tpoint.hpp"
#include "tcal/version.hpp"

namespace py = pybind11;
using tcal::Calibration;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// nlohmann::json ↔ Python objects through the json module: exact for
/// numbers (17 digits) and simple.
py::object to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}
nlohmann::json to_json_value(const py::handle& o, const std::string& what) {
  const std::string text = py::str(py::module_::import("json").attr("dumps")(o));
  return tcal::parse_json(text, what);
}

/// The arguments broadcast against each other, as contiguous float64 arrays.
std::vector<Array> broadcast(const std::vector<py::object>& args) {
  py::module_ np = py::module_::import("numpy");
  py::list arrays;
  for (const auto& a : args) arrays.append(np.attr("asarray")(a, "float64"));
  py::tuple b = np.attr("broadcast_arrays")(*arrays);
  std::vector<Array> out;
  for (const auto& a : b) out.push_back(Array::ensure(a));
  return out;
}

/// A result array of the broadcast shape (a Python float for 0-d inputs).
py::object shaped(Array a, const Array& like) {
  if (like.ndim() == 0) return py::float_(a.data()[0]);
  std::vector<py::ssize_t> shape(like.shape(), like.shape() + like.ndim());
  return a.attr("reshape")(shape);
}

bool is_path(const py::handle& o) {
  return py::isinstance<py::str>(o) || py::hasattr(o, "__fspath__");
}
std::string as_path(const py::handle& o) {
  return py::str(py::module_::import("os").attr("fspath")(o));
}

/// A mapping of columns (name → sequence) as the CSV text tcal reads, so
/// that columns and files go through the same checks. Numbers are written
/// to 17 significant digits (exact); None and NaN are empty cells.
std::string columns_to_csv(const py::dict& cols) {
  std::vector<std::string> header;
  std::vector<py::list> values;
  std::size_t n = 0;
  for (const auto& [k, v] : cols) {
    header.push_back(py::str(k));
    py::list l;
    if (py::isinstance<py::str>(v))
      throw tcal::InputError("columns: '" + header.back() + "' is a string, not a sequence");
    for (const auto& e : v) l.append(e);
    if (values.empty()) n = l.size();
    if (l.size() != n)
      throw tcal::InputError(fmt::format("columns: '{}' has {} values, '{}' has {}", header.front(),
                                         n, header.back(), l.size()));
    values.push_back(l);
  }
  if (header.empty()) throw tcal::InputError("columns: no columns");
  std::ostringstream out;
  tcal::CsvWriter w(out);
  w.write_row(header);
  std::vector<std::string> row(header.size());
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < header.size(); ++c) {
      const py::handle e = values[c][i];
      if (e.is_none()) {
        row[c].clear();
      } else if (py::isinstance<py::str>(e)) {
        row[c] = py::str(e);
      } else {
        const double d = py::float_(py::reinterpret_borrow<py::object>(e));
        row[c] = std::isnan(d) ? std::string() : fmt::format("{:.17g}", d);
      }
    }
    w.write_row(row);
  }
  return out.str();
}

/// Sightings from a path or from columns, with what provenance needs.
struct Input {
  std::vector<tcal::Sighting> sightings;
  std::string source, sha256;
};
Input read_input(const py::object& in, const tcal::SightingRequirements& req,
                 const std::string& format = "csv") {
  Input r;
  if (is_path(in)) {
    tcal::HashingInput h(as_path(in));
    r.sightings = format == "tpoint" ? tcal::read_tpoint(h.stream(), h.source())
                                     : tcal::read_sightings(h.stream(), h.source(), req);
    r.source = as_path(in);
    r.sha256 = h.sha256_hex();
    return r;
  }
  if (!py::isinstance<py::dict>(in)) throw tcal::InputError("expected a path or a dict of columns");
  if (format != "csv") throw tcal::InputError("format: columns are read as csv");
  const std::string text = columns_to_csv(in.cast<py::dict>());
  std::istringstream s(text);
  r.sightings = tcal::read_sightings(s, "<columns>", req);
  r.source = "<columns>";
  r.sha256 = tcal::sha256_hex(text);
  return r;
}

Eigen::Vector3d lever_arm_or(const std::optional<std::array<double, 3>>& l,
                             const Eigen::Vector3d& fallback) {
  return l ? Eigen::Vector3d((*l)[0], (*l)[1], (*l)[2]) : fallback;
}

// The ranges the command line holds its inputs to, so that Python refuses
// what the CLI refuses, in the CLI's words (tcal.InputError, a ValueError).
// Cells of a sightings CSV (the sightings reader): "100.000000 is outside
// [-90, 90]" after the argument's name.
void check_cell(double v, double lo, double hi, const char* name) {
  if (!std::isfinite(v))
    throw tcal::InputError(
        fmt::format("{}: {} {}", name, v, tcal::describe(tcal::NumberStatus::not_finite)));
  if (v < lo || v > hi)
    throw tcal::InputError(
        fmt::format("{}: {} is outside [{}, {}]", name,
                    std::abs(v) < 1e9 ? tcal::format_fixed(v, 6) : fmt::format("{:g}", v),
                    tcal::format_fixed(lo, 0), tcal::format_fixed(hi, 0)));
}
// Flags (cli_common's finite_in and positive_up_to): "2 is outside [-1, 1]".
void check_flag(double v, double lo, double hi, const char* name, bool open_low = false) {
  tcal::checked_in(v, tcal::NumberRange{lo, hi, open_low}, name);
}
// --refraction-k and --wavelength-um (add_refraction_option,
// add_wavelength_option).
void check_refraction_k(double k) {
  check_flag(k, -tcal::kMaxRefractionK, tcal::kMaxRefractionK, "refraction_k");
}
void check_wavelength(double um) {
  check_flag(um, tcal::kMinWavelengthUm, tcal::kMaxWavelengthUm, "wavelength_um");
}

/// guide/display over arrays: `f(att, a)` for each element, the attitude
/// and the angles (named `az_name`, `el_name`) in the sightings reader's
/// ranges.
template <typename F>
py::tuple map_pointing(const Calibration& cal, const py::object& h, const py::object& p,
                       const py::object& r, const py::object& a, const py::object& e,
                       const std::optional<py::tuple>& rates, const char* az_name,
                       const char* el_name, F f) {
  std::vector<py::object> args{h, p, r, a, e};
  if (rates) {
    if (rates->size() != 3)
      throw tcal::InputError("rates: expected (heading, pitch, roll) rates in deg/s");
    for (const auto& x : *rates) args.push_back(py::reinterpret_borrow<py::object>(x));
  }
  const auto b = broadcast(args);
  const py::ssize_t n = b[0].size();
  Array out_a(n), out_e(n);
  double* oa = out_a.mutable_data();
  double* oe = out_e.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    tcal::Sighting s;
    check_cell(b[0].data()[i], -360, 720, "heading");  // like the azimuths
    check_cell(b[1].data()[i], -90, 90, "pitch");
    check_cell(b[2].data()[i], -180, 180, "roll");
    check_cell(b[3].data()[i], -360, 720, az_name);
    check_cell(b[4].data()[i], -90, 90, el_name);
    s.attitude = {b[0].data()[i], b[1].data()[i], b[2].data()[i]};
    // The latency applies to rows with INS rates, as at the command line.
    if (rates) s.ins_rate_deg_s = Eigen::Vector3d(b[5].data()[i], b[6].data()[i], b[7].data()[i]);
    const tcal::AzElDeg v =
        f(tcal::attitude_at(s, cal.latency_s), {b[3].data()[i], b[4].data()[i]});
    oa[i] = v.az_deg;
    oe[i] = v.el_deg;
  }
  return py::make_tuple(shaped(out_a, b[0]), shaped(out_e, b[0]));
}

py::dict mount_dict(const tcal::MountModel& m) {
  py::dict d;
  for (const auto& t : tcal::kMountTermTable) d[t.name] = tcal::rad_to_deg(m[t.id]);
  return d;
}

py::tuple angles_of(const Eigen::Matrix3d& T) {
  const tcal::EulerRad e = tcal::matrix_to_euler(T);
  return py::make_tuple(tcal::rad_to_deg(e.alpha_rad), tcal::rad_to_deg(e.beta_rad),
                        tcal::rad_to_deg(e.gamma_rad));
}

/// What tcal.fine returns.
struct FineOutput {
  Calibration calibration;  ///< the whole file, as `tcal fine -o` writes it
  tcal::FineResult result;
};

py::dict residuals_dict(const tcal::FineResult& r) {
  const std::size_t n = r.residuals.size();
  Array az(n), el(n), tot(n), nrm(n);
  py::array_t<long long> line(n);
  py::array_t<bool> out(n);
  py::list ids;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& x = r.residuals[i];
    ids.append(x.id);
    line.mutable_data()[i] = static_cast<long long>(x.line);
    az.mutable_data()[i] = x.az_deg;
    el.mutable_data()[i] = x.el_deg;
    tot.mutable_data()[i] = x.total_deg;
    nrm.mutable_data()[i] = x.normalized;
    out.mutable_data()[i] = x.outlier;
  }
  py::dict d;
  d["id"] = ids;
  d["line"] = line;
  d["residual_az_deg"] = az;
  d["residual_el_deg"] = el;
  d["residual_deg"] = tot;
  d["normalized"] = nrm;
  d["outlier"] = out;
  return d;
}

FineOutput fine(const py::object& input, const std::string& method, const std::string& terms,
                bool robust, bool given_noise, const py::object& noise, const py::object& coarse,
                std::optional<double> sigma_heading, std::optional<double> sigma_pitch,
                std::optional<double> sigma_roll, std::optional<double> sigma_tracking,
                std::optional<double> sigma_encoder, std::optional<double> sigma_target,
                std::optional<double> sigma_position, double refraction_k,
                const std::optional<std::array<double, 3>>& lever_arm, bool estimate_lever_arm,
                std::optional<double> latency, double wavelength_um, const std::string& format,
                unsigned seed, const py::object& term_prior) {
  using tcal::InputError;
  // The request `tcal fine` fills from its flags, checked by the same
  // fine_setup(): one message for a bad value, the option named as Python
  // names it.
  tcal::FineRequest r;
  r.method = method;
  r.terms = terms;
  r.format = format;
  r.robust = robust;
  r.given_noise = given_noise;
  r.seed = seed;
  // {"CA": 0.05, "TX": None} or ["CA=0.05", "TX=none"], checked as --term-prior is.
  if (py::isinstance<py::dict>(term_prior)) {
    for (const auto& [k, v] : term_prior.cast<py::dict>()) {
      const std::string name = py::str(k);
      if (v.is_none()) {
        r.term_prior.push_back(name + "=none");
      } else if (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)) {
        r.term_prior.push_back(fmt::format("{}={}", name, v.cast<double>()));
      } else {
        throw InputError("term_prior: the prior sigma of " + name +
                         " must be a number of degrees or None");
      }
    }
  } else if (!term_prior.is_none()) {
    r.term_prior = term_prior.cast<std::vector<std::string>>();
  }
  if (is_path(noise))
    r.noise_file = as_path(noise);
  else if (!noise.is_none())
    r.noise = to_json_value(noise, "noise");
  r.sigma_heading = sigma_heading;
  r.sigma_pitch = sigma_pitch;
  r.sigma_roll = sigma_roll;
  r.sigma_tracking = sigma_tracking;
  r.sigma_encoder = sigma_encoder;
  r.sigma_target = sigma_target;
  r.sigma_position = sigma_position;
  if (is_path(coarse))
    r.coarse_file = as_path(coarse);
  else if (!coarse.is_none())
    r.coarse = coarse.cast<const Calibration&>();
  if (lever_arm) r.lever_arm = Eigen::Vector3d((*lever_arm)[0], (*lever_arm)[1], (*lever_arm)[2]);
  r.estimate_lever_arm = estimate_lever_arm;
  r.latency = latency;
  r.refraction_k = refraction_k;
  r.wavelength_um = wavelength_um;
  const tcal::FineSetup setup = tcal::fine_setup(r, tcal::OptionFace::keyword);
  const tcal::FineOptions& fo = setup.options;
  const tcal::SightingRequirements& req = setup.requirements;
  const Input in = read_input(input, req, format);
  FineOutput out;
  {
    py::gil_scoped_release free;
    out.result = tcal::fine_calibrate(in.sightings, fo);
  }
  out.calibration = tcal::fine_calibration_file(out.result, fo, in.sightings.size(),
                                                {"fine", in.source, in.sha256, ""});
  return out;
}

/// A JSON value as Python's json module reads it (dicts, lists, floats).
py::object json_to_python(const nlohmann::ordered_json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

/// The calibration's uncertainty, or the CLI's refusal of a coarse one.
tcal::StoredUncertainty fine_uncertainty(const Calibration& cal, const char* verb) {
  if (cal.kind != tcal::CalibrationKind::fine)
    throw tcal::InputError(std::string(verb) +
                           ": a coarse calibration has no covariance to test against: check, "
                           "compare and monitor take fine ones");
  return tcal::stored_uncertainty(cal, "<calibration>");
}

tcal::SightingRequirements check_requirements(const Calibration& cal, double refraction_k,
                                              const std::optional<std::array<double, 3>>& lever,
                                              double wavelength_um) {
  check_refraction_k(refraction_k);
  check_wavelength(wavelength_um);
  tcal::SightingRequirements req{true, true, refraction_k};
  req.lever_arm_i_m = lever_arm_or(lever, cal.lever_arm_i_m);
  req.wavelength_um = wavelength_um;
  return req;
}

py::object check_py(const Calibration& cal, const py::object& input, double refraction_k,
                    const std::optional<std::array<double, 3>>& lever_arm, double wavelength_um) {
  const tcal::StoredUncertainty u = fine_uncertainty(cal, "check");
  const Input in =
      read_input(input, check_requirements(cal, refraction_k, lever_arm, wavelength_um));
  if (in.sightings.size() < 3)
    throw tcal::InputError(
        in.source, 0, 0, fmt::format("{} sightings; check needs at least 3", in.sightings.size()));
  return json_to_python(tcal::to_json(tcal::check_calibration(cal, u, in.sightings)));
}

py::object compare_py(const Calibration& a, const Calibration& b) {
  const tcal::StoredUncertainty ua = fine_uncertainty(a, "compare");
  const tcal::StoredUncertainty ub = fine_uncertainty(b, "compare");
  return json_to_python(tcal::to_json(tcal::compare_calibrations(a, ua, b, ub)));
}

/// tcal.Monitor: tcal::Monitor with the sightings' requirements.
struct PyMonitor {
  tcal::Monitor monitor;
  tcal::SightingRequirements req;
  bool residuals;
  py::list feed(const py::object& input) {
    const Input in = read_input(input, req);
    py::list out;
    for (const tcal::Sighting& s : in.sightings)
      for (const tcal::MonitorEvent& e : monitor.feed(s))
        if (residuals || e.kind != tcal::MonitorEvent::Kind::sighting)
          out.append(json_to_python(monitor.to_json(e)));
    return out;
  }
};

PyMonitor make_monitor(const Calibration& cal, double arl, double k, std::int64_t window,
                       std::int64_t every, bool residuals, double refraction_k,
                       const std::optional<std::array<double, 3>>& lever_arm,
                       double wavelength_um) {
  // The CLI's ranges, in its words after the argument's name.
  check_flag(arl, 2, 1e15, "arl", false);
  check_flag(k, 0, 100, "k", false);
  if (window < 3 || window > 10'000'000)
    throw tcal::InputError(fmt::format("window: {} is outside [3, 10000000]", window));
  if (every < 0 || every > 1'000'000'000)
    throw tcal::InputError(fmt::format("every: {} is outside [0, 1000000000]", every));
  tcal::MonitorOptions mo;
  mo.arl0 = arl;
  mo.k = k;
  mo.window = static_cast<std::size_t>(window);
  mo.every = static_cast<std::size_t>(every);
  const tcal::StoredUncertainty u = fine_uncertainty(cal, "monitor");
  return PyMonitor{tcal::Monitor(cal, u, mo),
                   check_requirements(cal, refraction_k, lever_arm, wavelength_um), residuals};
}

py::dict verify(const Calibration& cal, const py::object& input, double fov,
                std::optional<double> threshold, double refraction_k,
                const std::optional<std::array<double, 3>>& lever_arm, double wavelength_um) {
  if (!(fov > 0 && fov <= 180)) throw tcal::InputError("fov: expected a number in (0, 180]");
  if (threshold) check_flag(*threshold, 0, 180, "threshold", true);
  check_refraction_k(refraction_k);
  check_wavelength(wavelength_um);
  tcal::SightingRequirements req{true, true, refraction_k};
  req.lever_arm_i_m = lever_arm_or(lever_arm, cal.lever_arm_i_m);
  req.wavelength_um = wavelength_um;
  const Input in = read_input(input, req);
  const double half = fov / 2, thr = threshold.value_or(half);
  const std::size_t n = in.sightings.size();
  Array da(n), de(n), ta(n), te(n), ea(n), ee(n), et(n);
  py::array_t<bool> in_fov(n), pass(n);
  py::list ids;
  double sum2 = 0, worst = 0;
  std::size_t inside = 0, passed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& x = in.sightings[i];
    const tcal::AzElDeg shown = tcal::display(cal, tcal::attitude_at(x, cal.latency_s), *x.encoder);
    const tcal::PointingError e = tcal::pointing_error(shown, *x.target_n);
    const bool f = std::abs(e.az_deg * std::cos(tcal::deg_to_rad(x.target_n->el_deg))) <= half &&
                   std::abs(e.el_deg) <= half;
    const bool ok = e.total_deg <= thr;
    ids.append(x.id);
    da.mutable_data()[i] = shown.az_deg;
    de.mutable_data()[i] = shown.el_deg;
    ta.mutable_data()[i] = x.target_n->az_deg;
    te.mutable_data()[i] = x.target_n->el_deg;
    ea.mutable_data()[i] = e.az_deg;
    ee.mutable_data()[i] = e.el_deg;
    et.mutable_data()[i] = e.total_deg;
    in_fov.mutable_data()[i] = f;
    pass.mutable_data()[i] = ok;
    inside += f;
    passed += ok;
    sum2 += e.total_deg * e.total_deg;
    worst = std::max(worst, e.total_deg);
  }
  py::dict d;
  d["id"] = ids;
  d["display_az_deg"] = da;
  d["display_el_deg"] = de;
  d["target_az_deg"] = ta;
  d["target_el_deg"] = te;
  d["error_az_deg"] = ea;
  d["error_el_deg"] = ee;
  d["error_deg"] = et;
  d["in_fov"] = in_fov;
  d["pass"] = pass;
  d["rms_error_deg"] = std::sqrt(sum2 / static_cast<double>(n));
  d["max_error_deg"] = worst;
  d["inside_fraction"] = static_cast<double>(inside) / static_cast<double>(n);
  d["threshold_deg"] = thr;
  d["passed"] = passed;
  d["ok"] = passed == n;
  return d;
}

/// `v` as `tcal simulate` writes it with `decimals` and the CSV reader reads
/// it back: the same double the command line's next step sees.
double as_written(double v, int decimals) {
  return tcal::parse_number(tcal::format_fixed(v, decimals)).value;
}

py::dict drive_dict(const tcal::SimulatedDrive& d, bool written) {
  const std::size_t n = d.sightings.size();
  const char* names[] = {"ins_heading_deg", "ins_pitch_deg",      "ins_roll_deg",
                         "encoder_az_deg",  "encoder_el_deg",     "vehicle_lat_deg",
                         "vehicle_lon_deg", "vehicle_h_m",        "target_lat_deg",
                         "target_lon_deg",  "target_h_m",         "target_az_deg",
                         "target_el_deg",   "true_target_az_deg", "true_target_el_deg"};
  std::vector<Array> cols;
  for (std::size_t k = 0; k < std::size(names); ++k) cols.emplace_back(n);
  py::list ids;
  bool positions = n > 0 && d.sightings.front().target_position.has_value();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& s = d.sightings[i];
    ids.append(s.id);
    const double nan = std::nan("");
    const double v[] = {s.attitude.heading_deg,
                        s.attitude.pitch_deg,
                        s.attitude.roll_deg,
                        s.encoder->az_deg,
                        s.encoder->el_deg,
                        s.vehicle_position ? s.vehicle_position->lat_deg : nan,
                        s.vehicle_position ? s.vehicle_position->lon_deg : nan,
                        s.vehicle_position ? s.vehicle_position->h_m : nan,
                        s.target_position ? s.target_position->lat_deg : nan,
                        s.target_position ? s.target_position->lon_deg : nan,
                        s.target_position ? s.target_position->h_m : nan,
                        s.target_n->az_deg,
                        s.target_n->el_deg,
                        d.true_targets[i].az_deg,
                        d.true_targets[i].el_deg};
    // The decimals of apps/simulate.cpp's sightings files.
    const int decimals[] = {6, 6, 6, 6, 6, 9, 9, 3, 9, 9, 3, 9, 9, 17, 17};
    for (std::size_t k = 0; k < std::size(names); ++k)
      cols[k].mutable_data()[i] =
          written && decimals[k] < 17 ? as_written(v[k], decimals[k]) : v[k];
  }
  py::dict out;
  out["id"] = ids;
  for (std::size_t k = 0; k < std::size(names); ++k) {
    // The columns `tcal simulate` writes, plus the measured and true target
    // angles; star drives have no target positions.
    const std::string name = names[k];
    if (!positions && name.rfind("target_", 0) == 0 && name != "target_az_deg" &&
        name != "target_el_deg")
      continue;
    // As written: the file's columns only (target angles only for stars).
    if (written && (name.rfind("true_", 0) == 0 ||
                    (positions && (name == "target_az_deg" || name == "target_el_deg"))))
      continue;
    out[names[k]] = cols[k];
  }
  return out;
}

py::dict simulate(const py::object& config, std::optional<unsigned> seed, bool written) {
  tcal::CampaignConfig cfg;
  if (config.is_none())
    cfg = tcal::read_campaign_config(std::nullopt);
  else if (is_path(config))
    cfg = tcal::read_campaign_config(as_path(config));
  else
    cfg = tcal::campaign_config_from_json(to_json_value(config, "config"), "config");
  const unsigned s = seed.value_or(cfg.seed);
  tcal::Campaign c;
  {
    py::gil_scoped_release free;
    c = tcal::simulate_campaign(cfg, s);
  }
  py::dict out;
  out["seed"] = s;
  out["truth"] = cfg.truth;
  out["noise"] = to_python(tcal::to_json(cfg.noise));
  out["level_digits"] = py::make_tuple(c.level_digits[0], c.level_digits[1], c.level_digits[2]);
  out["ins_pitch_deg"] = c.ins_pitch_deg;
  out["ins_roll_deg"] = c.ins_roll_deg;
  // The arguments of `tcal coarse` for the level session, as level.args.
  out["level_args"] = fmt::format(
      "--level-unit digits --level-digit {} --level-az0 {:.0f} --level-az180 {:.0f} "
      "--level-az90 {:.0f} --ins-pitch {:.4f} --ins-roll {:.4f} --encoder-el {:.4f}",
      cfg.level.digit_mm_per_m, c.level_digits[0], c.level_digits[1], c.level_digits[2],
      c.ins_pitch_deg, c.ins_roll_deg, cfg.level_encoder_el_deg);
  out["calibration"] = drive_dict(c.calibration, written);
  out["verification"] = drive_dict(c.verification, written);
  return out;
}

py::tuple target(const py::tuple& from, const py::tuple& to, double refraction_k) {
  if (from.size() != 3 || to.size() != 3)
    throw tcal::InputError("target: expected (lat, lon, h) for both points");
  check_refraction_k(refraction_k);
  std::vector<py::object> args;
  for (const auto& x : from) args.push_back(py::reinterpret_borrow<py::object>(x));
  for (const auto& x : to) args.push_back(py::reinterpret_borrow<py::object>(x));
  const auto b = broadcast(args);
  const py::ssize_t n = b[0].size();
  Array az(n), el(n), rg(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const tcal::GeodeticPosition v{b[0].data()[i], b[1].data()[i], b[2].data()[i]};
    const tcal::GeodeticPosition t{b[3].data()[i], b[4].data()[i], b[5].data()[i]};
    tcal::validate_position(v, "vehicle");
    tcal::validate_position(t, "target");
    const tcal::TargetAngles a = tcal::target_angles(v, t, refraction_k);
    az.mutable_data()[i] = a.az_deg;
    el.mutable_data()[i] = a.el_deg;
    rg.mutable_data()[i] = a.range_m;
  }
  return py::make_tuple(shaped(az, b[0]), shaped(el, b[0]), shaped(rg, b[0]));
}

}  // namespace

PYBIND11_MODULE(_tcal, m) {
  m.doc() =
      "tcal: calibration and pointing of the tracking turntable of a vehicle-borne EO system.\n\n"
      "Degrees everywhere; arrays broadcast as in numpy. Errors raise tcal.InputError (bad "
      "input: the message names the file, line and column, or the argument; also a ValueError) "
      "or tcal.ModelError, both tcal.Error (a RuntimeError).";
  m.attr("__version__") = tcal::kVersion;

  static py::exception<tcal::Error> error(m, "Error", PyExc_RuntimeError);
  // Bad input is a ValueError too, as Python code expects of a bad value.
  static py::exception<tcal::InputError> input_error(
      m, "InputError", py::make_tuple(error, py::handle(PyExc_ValueError)));
  static py::exception<tcal::ModelError> model_error(m, "ModelError", error.ptr());
  // The most derived first: one translator sees every tcal exception.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const tcal::InputError& e) {
      input_error(e.what());
    } catch (const tcal::ModelError& e) {
      model_error(e.what());
    } catch (const tcal::Error& e) {
      error(e.what());
    }
  });

  py::class_<Calibration>(m, "Calibration",
                          "A calibration (SPEC 3): T_i_t, mount terms, latency, lever arm, and "
                          "what the file carries besides (extra).")
      .def_property_readonly(
          "kind", [](const Calibration& c) { return tcal::to_string(c.kind); },
          "'fine' or 'coarse'")
      .def_property_readonly(
          "T_i_t", [](const Calibration& c) { return Eigen::Matrix3d(c.T_i_t); },
          "3×3 rotation, v_t = T_i_t v_i (a copy)")
      .def_property_readonly(
          "angles_deg", [](const Calibration& c) { return angles_of(c.T_i_t); },
          "(alpha, beta, gamma) of eq. 3, deg")
      .def_property_readonly(
          "mount", [](const Calibration& c) { return mount_dict(c.mount); },
          "mount terms by TPOINT name, deg")
      .def_property_readonly(
          "latency_s", [](const Calibration& c) { return c.latency_s; },
          "INS time minus turntable time, s (SPEC 5.1)")
      .def_property_readonly(
          "lever_arm_i_m", [](const Calibration& c) { return Eigen::Vector3d(c.lever_arm_i_m); },
          "turntable centre from the position point, frame i, m")
      .def_property_readonly(
          "delta_pitch_deg", [](const Calibration& c) { return c.delta_pitch_deg; },
          "coarse only: ΔP, deg")
      .def_property_readonly(
          "delta_roll_deg", [](const Calibration& c) { return c.delta_roll_deg; },
          "coarse only: ΔR, deg")
      .def_property_readonly(
          "extra", [](const Calibration& c) { return to_python(c.extra); },
          "the rest of the file (uncertainty, fit, provenance, ...) as a dict")
      .def(
          "to_json", [](const Calibration& c) { return tcal::calibration_to_json(c); },
          "the calibration file's JSON text (as `tcal fine -o` writes it)")
      .def(
          "save",
          [](const Calibration& c, const py::object& path) {
            tcal::write_calibration(c, as_path(path));
          },
          py::arg("path"), "writes the calibration file atomically")
      .def(
          "guide",
          [](const Calibration& c, const py::object& h, const py::object& p, const py::object& r,
             const py::object& az, const py::object& el, const std::optional<py::tuple>& rates) {
            return map_pointing(
                c, h, p, r, az, el, rates, "target_az", "target_el",
                [&](const tcal::Attitude& a, tcal::AzElDeg t) { return tcal::guide(c, a, t); });
          },
          py::arg("heading"), py::arg("pitch"), py::arg("roll"), py::arg("target_az"),
          py::arg("target_el"), py::arg("rates") = py::none(),
          "Digital guidance (as `tcal guide`): encoder commands (command_az, command_el) in deg\n"
          "for targets at geographic (target_az, target_el) seen with INS attitude (heading,\n"
          "pitch, roll), all deg. rates=(heading_rate, pitch_rate, roll_rate) in deg/s applies\n"
          "the calibration's latency, as for CSV rows with the INS rate columns.")
      .def(
          "display",
          [](const Calibration& c, const py::object& h, const py::object& p, const py::object& r,
             const py::object& az, const py::object& el, const std::optional<py::tuple>& rates) {
            return map_pointing(
                c, h, p, r, az, el, rates, "encoder_az", "encoder_el",
                [&](const tcal::Attitude& a, tcal::AzElDeg e) { return tcal::display(c, a, e); });
          },
          py::arg("heading"), py::arg("pitch"), py::arg("roll"), py::arg("encoder_az"),
          py::arg("encoder_el"), py::arg("rates") = py::none(),
          "Display values (as `tcal display`): geographic (az, el) in deg of the line of sight at\n"
          "encoder readings (encoder_az, encoder_el) with INS attitude (heading, pitch, roll).\n"
          "rates as for guide().")
      .def("__repr__", [](const Calibration& c) {
        const tcal::EulerRad e = tcal::matrix_to_euler(c.T_i_t);
        return fmt::format("<tcal.Calibration {} alpha={:.6f} beta={:.6f} gamma={:.6f} deg>",
                           tcal::to_string(c.kind), tcal::rad_to_deg(e.alpha_rad),
                           tcal::rad_to_deg(e.beta_rad), tcal::rad_to_deg(e.gamma_rad));
      });

  m.def(
      "load_calibration",
      [](const py::object& path) { return tcal::read_calibration(as_path(path)); }, py::arg("path"),
      "Reads a calibration JSON (coarse or fine); raises InputError at file:line:col.");
  m.def("parse_calibration", &tcal::parse_calibration, py::arg("text"),
        py::arg("source") = "<string>",
        "Parses calibration JSON text; `source` names it in error messages.");

  py::class_<FineOutput>(m, "FineResult", "The result of tcal.fine().")
      .def_readonly("calibration", &FineOutput::calibration,
                    "the calibration, with everything `tcal fine -o` writes (extra)")
      .def_property_readonly(
          "parameter_names", [](const FineOutput& f) { return f.result.parameters.fitted_names(); },
          "names of the fitted parameters (rot_x, rot_y, rot_z, terms)")
      .def_property_readonly(
          "covariance",
          [](const FineOutput& f) { return Eigen::MatrixXd(f.result.parameters.covariance); },
          "covariance of the fitted parameters, deg² (order of parameter_names)")
      .def_property_readonly(
          "correlation",
          [](const FineOutput& f) { return Eigen::MatrixXd(f.result.parameters.correlation()); },
          "their correlation matrix")
      .def_property_readonly(
          "angles_covariance_deg2",
          [](const FineOutput& f) {
            const double d = tcal::rad_to_deg(1.0);
            return Eigen::Matrix3d(f.result.angles_covariance * d * d);
          },
          "covariance of (alpha, beta, gamma), deg²")
      .def_property_readonly(
          "residuals", [](const FineOutput& f) { return residuals_dict(f.result); },
          "per sighting: id, line, residual_az_deg (× cos E), residual_el_deg, "
          "residual_deg, normalized, outlier (arrays)")
      .def_property_readonly("rms_deg", [](const FineOutput& f) { return f.result.rms_deg; })
      .def_property_readonly("chi2", [](const FineOutput& f) { return f.result.chi2; })
      .def_property_readonly("dof", [](const FineOutput& f) { return f.result.dof; })
      .def_property_readonly("used", [](const FineOutput& f) { return f.result.used; })
      .def_property_readonly("excluded", [](const FineOutput& f) { return f.result.excluded; })
      .def_property_readonly("converged",
                             [](const FineOutput& f) { return f.result.status.converged(); })
      .def_property_readonly(
          "termination",
          [](const FineOutput& f) {
            return std::string(tcal::termination_name(f.result.status.termination));
          },
          "convergence, no_convergence or failure (the calibration file's fit.status)")
      .def_property_readonly(
          "solver_message", [](const FineOutput& f) { return f.result.status.message; },
          "the criterion that stopped the solver")
      .def_property_readonly("warnings", [](const FineOutput& f) { return f.result.warnings; })
      .def_property_readonly(
          "predicted_pointing_sigma_deg",
          [](const FineOutput& f) { return f.result.predicted_pointing_sigma_deg; })
      .def(
          "write_residuals",
          [](const FineOutput& f, const py::object& path) {
            tcal::OutputFile out(as_path(path));
            tcal::write_residuals_csv(f.result, out.stream());
            out.commit();
          },
          py::arg("path"), "writes the residuals CSV of `tcal fine --residuals`");

  m.def("fine", &fine, py::arg("sightings"), py::kw_only(), py::arg("method") = "ml",
        py::arg("terms") = "auto", py::arg("robust") = true, py::arg("given_noise") = false,
        py::arg("noise") = py::none(), py::arg("coarse") = py::none(),
        py::arg("sigma_heading") = py::none(), py::arg("sigma_pitch") = py::none(),
        py::arg("sigma_roll") = py::none(), py::arg("sigma_tracking") = py::none(),
        py::arg("sigma_encoder") = py::none(), py::arg("sigma_target") = py::none(),
        py::arg("sigma_position") = py::none(), py::arg("refraction_k") = 0.0,
        py::arg("lever_arm") = py::none(), py::arg("estimate_lever_arm") = false,
        py::arg("latency") = py::none(), py::arg("wavelength_um") = tcal::kDefaultWavelengthUm,
        py::arg("format") = "csv", py::arg("seed") = 1u, py::arg("term_prior") = py::none(),
        "Fine calibration (as `tcal fine`). `sightings` is a path to a sightings CSV (SPEC 3; a\n"
        "TPOINT file with format='tpoint') or a dict of columns named as in the CSV (arrays or\n"
        "lists; None/NaN for empty cells). Options as the CLI's flags: method ml|svd|paper,\n"
        "terms auto|none|all|'IE,CA,...', robust (False = --no-robust), given_noise, noise (a\n"
        "profile path or dict), coarse (a path or Calibration seeding IE), sigma_* (deg; m for\n"
        "position), refraction_k, lever_arm (x, y, z) m, estimate_lever_arm, latency (s; None:\n"
        "estimated when the sightings have INS rates), wavelength_um, term_prior (a dict of\n"
        "term: sigma deg or None, as --term-prior). Returns a FineResult:\n"
        ".calibration, .covariance, .residuals, ...");
  m.def("verify", &verify, py::arg("calibration"), py::arg("sightings"), py::kw_only(),
        py::arg("fov") = 1.0, py::arg("threshold") = py::none(), py::arg("refraction_k") = 0.0,
        py::arg("lever_arm") = py::none(), py::arg("wavelength_um") = tcal::kDefaultWavelengthUm,
        "Drive verification (as `tcal verify`, paper Table 1): a dict with the columns of\n"
        "`tcal verify --csv` (display, target, errors, in_fov, pass) as arrays and the summary\n"
        "(rms_error_deg, max_error_deg, inside_fraction, passed, ok).");
  m.def("simulate", &simulate, py::arg("config") = py::none(), py::arg("seed") = py::none(),
        py::kw_only(), py::arg("as_written") = false,
        "A whole campaign (as `tcal simulate`) from a config path or dict (None: the defaults):\n"
        "a dict with 'truth' (Calibration), 'level_args' (the arguments of `tcal coarse`),\n"
        "'calibration' and 'verification' (dicts of columns, the CSV's names, unrounded, plus\n"
        "the true target angles), which tcal.fine() and tcal.verify() take as they are.\n"
        "as_written=True gives the columns exactly as `tcal simulate` writes sightings.csv and\n"
        "verify.csv (6 decimals for attitude and encoders, 9 for lat/lon, 3 for heights), so\n"
        "that fine() and verify() on them equal the command line's on the files.");
  m.def("target", &target, py::arg("vehicle"), py::arg("target"), py::kw_only(),
        py::arg("refraction_k") = 0.0,
        "Azimuth, elevation (deg) and slant range (m) of target = (lat, lon, h) seen from\n"
        "vehicle = (lat, lon, h) on WGS84 (as `tcal target`); each element an array.");

  m.def("check", &check_py, py::arg("calibration"), py::arg("sightings"), py::kw_only(),
        py::arg("refraction_k") = 0.0, py::arg("lever_arm") = py::none(),
        py::arg("wavelength_um") = tcal::kDefaultWavelengthUm,
        "Tests a few sightings (a path or a dict of columns, at least 3) against a fine\n"
        "calibration (as `tcal check --json`): a dict with the verdict, the test, the\n"
        "correction, moved_most, the pointing and the residuals (docs/in-service.md).");
  m.def("compare", &compare_py, py::arg("a"), py::arg("b"),
        "Two fine calibrations of one system (as `tcal compare --json`): a dict with the\n"
        "verdict, the test, every parameter's difference with sigma and z, the pointing.");
  py::class_<PyMonitor>(m, "Monitor",
                        "The in-service monitor (as `tcal monitor`): feed it sightings, get its\n"
                        "events as dicts (docs/in-service.md).")
      .def(py::init(&make_monitor), py::arg("calibration"), py::kw_only(), py::arg("arl") = 1e7,
           py::arg("k") = 1.0, py::arg("window") = 600, py::arg("every") = 0,
           py::arg("residuals") = false, py::arg("refraction_k") = 0.0,
           py::arg("lever_arm") = py::none(), py::arg("wavelength_um") = tcal::kDefaultWavelengthUm)
      .def("feed", &PyMonitor::feed, py::arg("sightings"),
           "Feeds sightings (a path or a dict of columns, in order); returns their events\n"
           "(alarm, estimate; also 'sighting' with residuals=True) as dicts.")
      .def(
          "summary", [](const PyMonitor& p) { return json_to_python(p.monitor.summary()); },
          "The summary line of `tcal monitor` as a dict.")
      .def_property_readonly("threshold", [](const PyMonitor& p) { return p.monitor.threshold(); })
      .def_property_readonly("statistic", [](const PyMonitor& p) { return p.monitor.statistic(); })
      .def_property_readonly("alarms", [](const PyMonitor& p) { return p.monitor.alarms(); })
      .def_property_readonly("count", [](const PyMonitor& p) { return p.monitor.count(); })
      .def_property_readonly("window_size",
                             [](const PyMonitor& p) { return p.monitor.window_size(); });
}
