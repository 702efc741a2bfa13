// In service (check.hpp, issue 29): new sightings against a stored
// calibration, and two calibrations against each other.
//
// Conventions: degrees, s and m at the interface (the file's covariance is
// in those units), radians and the fit's own parameters inside: the
// rotation as the tangent δ of Ceres' quaternion manifold (half the
// rotation angle, kTangentToRotation), the terms in rad. The residual, its
// Jacobian and the noise whitening are the fine calibration's own
// (fine_problem.hpp), so a sighting is weighted here exactly as the fit
// weighted it.
#include "tcal/check.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "check_model.hpp"
#include "fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/pointing.hpp"

namespace tcal {
namespace {

using fine_detail::FreeParameter;
using fine_detail::FreeSet;
using fine_detail::ObsList;
using fine_detail::Params;
using json = nlohmann::json;

/// ln Γ-regularised incomplete gamma: P(a, x) by its series (x < a + 1).
double gamma_p_series(double a, double x) {
  double sum = 1.0 / a, term = sum;
  for (int n = 1; n < 10000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-16) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

/// Q(a, x) by its continued fraction (modified Lentz; x ≥ a + 1).
double gamma_q_fraction(double a, double x) {
  constexpr double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-16) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

/// The regularised incomplete beta I_x(a, b) (continued fraction, Numerical
/// Recipes' betacf).
double beta_fraction(double a, double b, double x) {
  constexpr double tiny = 1e-300;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0, d = 1.0 - qab * x / qap;
  if (std::abs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m < 10000; ++m) {
    const int m2 = 2 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return h;
}
double beta_regularized(double a, double b, double x) {
  if (x <= 0) return 0.0;
  if (x >= 1) return 1.0;
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                                a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_fraction(a, b, x) / a;
  return 1.0 - front * beta_fraction(b, a, 1.0 - x) / b;
}

/// The covariance's file names and the fit's internal ones.
bool is_lever_name(const std::string& n) {
  return n == "lever_x_m" || n == "lever_y_m" || n == "lever_z_m";
}

/// The parameters named `names` as a FreeSet; false for a name that is no
/// parameter.
bool free_set_of(const std::vector<std::string>& names, FreeSet& fs, std::string& bad) {
  fs = FreeSet{};
  for (const std::string& n : names) {
    if (n == "rot_x" || n == "rot_y" || n == "rot_z") continue;
    if (n == "latency_s") {
      fs.latency = true;
    } else if (is_lever_name(n)) {
      fs.lever_arm = true;
    } else if (const auto t = mount_term_from_name(n)) {
      fs.terms[static_cast<int>(*t)] = true;
    } else {
      bad = n;
      return false;
    }
  }
  return true;
}

/// The internal covariance, in free_parameters(fs) order, of the file's
/// covariance `cov` over `names` (units deg, s, m); zero rows for the
/// parameters `names` lacks.
Eigen::MatrixXd internal_covariance(const std::vector<std::string>& names,
                                    const Eigen::MatrixXd& cov, const FreeSet& fs) {
  const std::vector<FreeParameter> fp = fine_detail::free_parameters(fs);
  const int u = static_cast<int>(fp.size());
  std::vector<int> at(fp.size(), -1);
  for (int i = 0; i < u; ++i)
    for (std::size_t j = 0; j < names.size(); ++j)
      if (names[j] == fp[static_cast<std::size_t>(i)].name)
        at[static_cast<std::size_t>(i)] = static_cast<int>(j);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(u, u);
  for (int a = 0; a < u; ++a)
    for (int b = 0; b < u; ++b) {
      const int ia = at[static_cast<std::size_t>(a)], ib = at[static_cast<std::size_t>(b)];
      if (ia < 0 || ib < 0) continue;
      C(a, b) = cov(ia, ib) /
                (fp[static_cast<std::size_t>(a)].to_unit * fp[static_cast<std::size_t>(b)].to_unit);
    }
  return C;
}

Params params_of(const Calibration& cal) {
  Params p;
  p.set_R(cal.T_i_t);
  p.terms = cal.mount.term_rad;
  p.latency_s = cal.latency_s;
  for (int c = 0; c < 3; ++c) p.lever_i_m[static_cast<std::size_t>(c)] = cal.lever_arm_i_m[c];
  return p;
}

/// Encoder grid over a domain: elevations low…high, azimuths along the
/// clockwise arc from…to (every azimuth when the arc is the full circle).
std::vector<AzElDeg> domain_grid(const std::array<double, 2>& el, const std::array<double, 2>& az,
                                 int n_el, int n_az) {
  const double lo = std::clamp(el[0], -89.0, 89.0), hi = std::clamp(el[1], -89.0, 89.0);
  double span = std::fmod(az[1] - az[0], 360.0);
  if (span < 0) span += 360.0;
  const bool full = span == 0.0 || (az[1] - az[0]) >= 360.0;
  std::vector<AzElDeg> g;
  const int ne = hi > lo ? std::max(n_el, 2) : 1;
  for (int i = 0; i < ne; ++i) {
    const double e = ne == 1 ? lo : lo + (hi - lo) * i / (ne - 1);
    for (int j = 0; j < n_az; ++j) {
      double a = full ? az[0] + 360.0 * j / n_az : az[0] + span * j / std::max(n_az - 1, 1);
      a = std::fmod(a, 360.0);
      if (a < 0) a += 360.0;
      g.push_back({a, e});
    }
  }
  return g;
}

/// Upper-tail verdict fields.
void chi2_verdict(double chi2, int dof, double level, double& p, double& thr) {
  p = dof > 0 ? chi2_upper_tail(chi2, dof) : 1.0;
  thr = dof > 0 ? chi2_quantile_upper(level, dof) : 0.0;
}

void refuse_coarse(const Calibration& c, const char* verb) {
  if (c.kind != CalibrationKind::fine)
    throw InputError(fmt::format(
        "{}: a coarse calibration has no covariance to test against; check a fine one", verb));
}

/// How well a calibration's noise scale is known, and the factor its
/// excluded sightings call for (CheckOptions::count_excluded).
struct ScaleInfo {
  double scale = 1.0;  ///< (ν + m c)/(ν + 2m), 1 when nothing was excluded
  double grow = 1.0;   ///< (ν + 2m)/ν: the redundancies with the excluded
  /// ν after the excluded are counted: the common factor's redundancy, the
  /// total over variance components; +inf for given noise.
  double nu = std::numeric_limits<double>::infinity();
};
ScaleInfo scale_info(const StoredUncertainty& su, bool count_excluded) {
  ScaleInfo out;
  const bool common = su.noise_method.rfind("common factor", 0) == 0;
  const bool components = su.noise_method.rfind("variance components", 0) == 0;
  if (su.noise_source != "noise_estimation" || (!common && !components)) return out;
  const double nu =
      common ? su.redundancy[1] : su.redundancy[0] + su.redundancy[1] + su.position_redundancy;
  if (!(nu > 0)) return out;
  out.nu = nu;
  if (count_excluded && su.excluded > 0) {
    const double m = su.excluded, c = FineOptions{}.outlier_chi2;
    out.scale = (nu + m * c) / (nu + 2 * m);
    out.grow = (nu + 2 * m) / nu;
    out.nu = nu + 2 * m;
  }
  return out;
}

/// Degrees of freedom of the check's noise scale (CheckResult::noise_dof):
/// +inf for given figures; the redundancy for a common factor; for
/// variance components Satterthwaite's 1 / Σ_g w_g² / r_g, w_g the share of
/// group g in the whitened noise of these sightings and r_g its redundancy
/// (a factor estimated from r_g has relative variance 2 / r_g).
double noise_dof(const ObsList& obs, const StoredUncertainty& su,
                 const fine_detail::NoiseScale& scale) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (su.noise_source != "noise_estimation") return inf;
  const std::string& m = su.noise_method;
  if (m.rfind("common factor", 0) == 0) return su.redundancy[1] > 0 ? su.redundancy[1] : inf;
  if (m.rfind("variance components", 0) != 0) return inf;
  std::array<double, 3> w{0, 0, 0};
  for (const auto& o : obs) {
    const Eigen::Matrix2d W = o.W();
    auto share = [&](const Eigen::Matrix2d& Q) { return (W * Q * W.transpose()).trace(); };
    w[0] += scale.theta[0] * share(o.Q(fine_detail::kInsGroup));
    if (scale.position > 0) {
      w[1] += scale.theta[1] * share(o.Q(fine_detail::kLosGroup) - o.Qp());
      w[2] += scale.position * share(o.Qp());
    } else {
      w[1] += scale.theta[1] * share(o.Q(fine_detail::kLosGroup));
    }
  }
  const double total = w[0] + w[1] + w[2];
  if (!(total > 0)) return inf;
  const std::array<double, 3> r{su.redundancy[0], su.redundancy[1], su.position_redundancy};
  double acc = 0;
  for (int g = 0; g < 3; ++g)
    if (r[static_cast<std::size_t>(g)] > 0)
      acc += std::pow(w[static_cast<std::size_t>(g)] / total, 2) / r[static_cast<std::size_t>(g)];
  return acc > 0 ? 1.0 / acc : inf;
}

}  // namespace

double chi2_upper_tail(double x, int dof) {
  if (dof < 1) throw std::invalid_argument("chi2_upper_tail: dof < 1");
  if (!(x > 0)) return 1.0;
  if (std::isinf(x)) return 0.0;
  const double a = 0.5 * dof, h = 0.5 * x;
  return h < a + 1.0 ? 1.0 - gamma_p_series(a, h) : gamma_q_fraction(a, h);
}

double chi2_quantile_upper(double alpha, int dof) {
  if (!(alpha > 0 && alpha < 1)) throw std::invalid_argument("chi2_quantile_upper: alpha");
  double lo = 0.0, hi = std::max(1.0, 2.0 * dof);
  while (chi2_upper_tail(hi, dof) > alpha) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chi2_upper_tail(mid, dof) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double f_upper_tail(double f, double d1, double d2) {
  if (!(d1 > 0) || !(d2 > 0)) throw std::invalid_argument("f_upper_tail: dof");
  if (!(f > 0)) return 1.0;
  if (std::isinf(d2)) {
    const double x = d1 * f, a = 0.5 * d1, h = 0.5 * x;
    return h < a + 1.0 ? 1.0 - gamma_p_series(a, h) : gamma_q_fraction(a, h);
  }
  return beta_regularized(0.5 * d2, 0.5 * d1, d2 / (d2 + d1 * f));
}

double f_quantile_upper(double alpha, double d1, double d2) {
  if (!(alpha > 0 && alpha < 1)) throw std::invalid_argument("f_quantile_upper: alpha");
  double lo = 0.0, hi = 2.0;
  while (f_upper_tail(hi, d1, d2) > alpha) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f_upper_tail(mid, d1, d2) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

StoredUncertainty stored_uncertainty(const Calibration& cal, const std::string& source,
                                     const std::string& text) {
  // At the key of `path` ("noise_estimation/variance_factors/line_of_sight"):
  // each key searched after its parent's (key_position() finds a key's first
  // occurrence, which may be another object's).
  auto fail = [&](const std::string& path, const std::string& msg) -> void {
    TextPosition at;
    std::size_t from = 0;
    bool found = !text.empty();
    for (std::size_t b = 0; found && b <= path.size();) {
      const std::size_t e = std::min(path.find('/', b), path.size());
      std::string quoted(1, '"');
      quoted.append(path, b, e - b);
      quoted.push_back('"');
      const std::size_t k = text.find(quoted, from);
      if (k == std::string::npos)
        found = false;
      else
        from = k;
      b = e + 1;
    }
    if (found) at = text_position(text, from);
    throw InputError(source, at.line, at.column, msg);
  };
  StoredUncertainty u;
  const json& x = cal.extra;
  if (const auto it = x.find("covariance"); it != x.end()) {
    const json& c = *it;
    if (!c.is_object() || !c.contains("parameters") || !c.contains("matrix") ||
        !c["parameters"].is_array() || !c["matrix"].is_array())
      fail("covariance", "'covariance' must be an object with 'parameters' and 'matrix'");
    for (const json& n : c["parameters"]) {
      if (!n.is_string()) fail("covariance", "'covariance.parameters' must hold names");
      u.names.push_back(n.get<std::string>());
    }
    FreeSet fs;
    std::string bad;
    if (!free_set_of(u.names, fs, bad))
      fail("covariance", "'covariance.parameters': unknown parameter '" + bad + "'");
    for (const char* r : {"rot_x", "rot_y", "rot_z"})
      if (std::find(u.names.begin(), u.names.end(), r) == u.names.end())
        fail("covariance", std::string("'covariance.parameters' lacks ") + r);
    const std::size_t n = u.names.size();
    if (fs.lever_arm)
      for (const char* r : {"lever_x_m", "lever_y_m", "lever_z_m"})
        if (std::find(u.names.begin(), u.names.end(), r) == u.names.end())
          fail("covariance", std::string("'covariance.parameters' lacks ") + r);
    const json& m = c["matrix"];
    if (m.size() != n)
      fail("covariance/matrix", fmt::format("'covariance.matrix' must be {0}×{0}", n));
    u.covariance.resize(static_cast<int>(n), static_cast<int>(n));
    for (std::size_t i = 0; i < n; ++i) {
      if (!m[i].is_array() || m[i].size() != n)
        fail("covariance/matrix", fmt::format("'covariance.matrix' must be {0}×{0}", n));
      for (std::size_t j = 0; j < n; ++j) {
        if (!m[i][j].is_number() || !std::isfinite(m[i][j].get<double>()))
          fail("covariance/matrix", "'covariance.matrix' must hold finite numbers");
        u.covariance(static_cast<int>(i), static_cast<int>(j)) = m[i][j].get<double>();
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double d = u.covariance(static_cast<int>(i), static_cast<int>(i));
      if (d < 0)
        fail("covariance/matrix",
             "'covariance.matrix' has a negative variance (" + u.names[i] + ")");
      for (std::size_t j = 0; j < i; ++j) {
        const double a = u.covariance(static_cast<int>(i), static_cast<int>(j)),
                     b = u.covariance(static_cast<int>(j), static_cast<int>(i));
        if (std::abs(a - b) > 1e-9 * std::max({std::abs(a), std::abs(b), d}) + 1e-300)
          fail("covariance/matrix", "'covariance.matrix' is not symmetric");
      }
    }
  }
  u.noise_source = "default";
  if (const auto ne = x.find("noise_estimation");
      ne != x.end() && ne->is_object() && ne->contains("given")) {
    try {
      u.noise_given = noise_model_from_json((*ne)["given"], source);
    } catch (const InputError& e) {
      fail("noise_estimation/given", std::string("'noise_estimation.given': ") + e.what());
    }
    if (const auto vf = ne->find("variance_factors"); vf != ne->end()) {
      if (!vf->is_object())
        fail("noise_estimation/variance_factors", "'variance_factors' must be an object");
      auto factor = [&](const char* k, double def) {
        if (!vf->contains(k)) return def;
        const json& v = (*vf)[k];
        if (!v.is_number() || !(v.get<double>() > 0) || !std::isfinite(v.get<double>()))
          fail(std::string("noise_estimation/variance_factors/") + k,
               std::string("'variance_factors.") + k + "' must be a positive number");
        return v.get<double>();
      };
      u.variance_factors = {factor("ins_attitude", 1.0), factor("line_of_sight", 1.0)};
      u.position_factor = factor("positions", 0.0);
    }
    if (const auto m = ne->find("method"); m != ne->end()) {
      if (!m->is_string())
        fail("noise_estimation/method", "'noise_estimation.method' must be a string");
      u.noise_method = m->get<std::string>();
    }
    if (const auto rd = ne->find("redundancy"); rd != ne->end()) {
      if (!rd->is_object()) fail("noise_estimation/redundancy", "'redundancy' must be an object");
      auto red = [&](const char* k) {
        if (!rd->contains(k)) return 0.0;
        const json& v = (*rd)[k];
        if (!v.is_number() || !(v.get<double>() >= 0) || !std::isfinite(v.get<double>()))
          fail(std::string("noise_estimation/redundancy/") + k,
               std::string("'redundancy.") + k + "' must be a number ≥ 0");
        return v.get<double>();
      };
      u.redundancy = {red("ins_attitude"), red("line_of_sight")};
      u.position_redundancy = red("positions");
    }
    u.noise_source = "noise_estimation";
  } else if (const auto nm = x.find("noise_model"); nm != x.end()) {
    try {
      u.noise_given = noise_model_from_json(*nm, source);
    } catch (const InputError& e) {
      fail("noise_model", std::string("'noise_model': ") + e.what());
    }
    u.noise_source = "noise_model";
  }
  if (const auto fit = x.find("fit"); fit != x.end() && fit->is_object()) {
    if (const auto ex = fit->find("excluded_count"); ex != fit->end()) {
      if (!ex->is_number_integer() || ex->get<long long>() < 0 || ex->get<long long>() > 1e9)
        fail("fit/excluded_count", "'fit.excluded_count' must be a whole number ≥ 0");
      u.excluded = static_cast<int>(ex->get<long long>());
    }
  }
  if (const auto un = x.find("uncertainty"); un != x.end() && un->is_object()) {
    if (const auto d = un->find("predicted_pointing_domain"); d != un->end()) {
      auto pair = [&](const char* k) -> std::optional<std::array<double, 2>> {
        if (!d->is_object() || !d->contains(k)) return std::nullopt;
        const json& v = (*d)[k];
        if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
          fail(std::string("uncertainty/predicted_pointing_domain/") + k,
               std::string("'predicted_pointing_domain.") + k + "' must be two numbers");
        return std::array<double, 2>{v[0].get<double>(), v[1].get<double>()};
      };
      u.domain_el_deg = pair("elevation_deg");
      u.domain_az_deg = pair("azimuth_deg");
      if (u.domain_el_deg && (*u.domain_el_deg)[0] > (*u.domain_el_deg)[1])
        fail("uncertainty/predicted_pointing_domain/elevation_deg",
             "'predicted_pointing_domain.elevation_deg' must be low, high");
    }
  }
  return u;
}

namespace check_detail {

CheckModel check_model(const Calibration& cal, const StoredUncertainty& su, const CheckOptions& opt,
                       std::vector<std::string>& notes) {
  CheckModel m;
  // The null's parameters (the stored covariance) and the correction's
  // (those and the extra terms, each with its tolerance prior).
  FreeSet stored;
  std::string bad;
  free_set_of(su.names, stored, bad);
  FreeSet& ext = m.ext;
  ext = stored;
  std::vector<bool>& extra_term = m.extra_term;
  extra_term.assign(kMountTermCount, false);
  for (const std::string& t : opt.extra_terms) {
    const auto id = mount_term_from_name(t);
    if (!id) throw InputError("check: unknown mount term '" + t + "'");
    const int k = static_cast<int>(*id);
    if (!ext.terms[k]) ext.terms[k] = true, extra_term[static_cast<std::size_t>(k)] = true;
  }
  m.fp = fine_detail::free_parameters(ext);
  const std::vector<FreeParameter>& fp = m.fp;
  const int u = static_cast<int>(fp.size());
  Eigen::MatrixXd& C0 = m.C0;
  C0 = su.names.empty() ? Eigen::MatrixXd::Zero(u, u)
                        : internal_covariance(su.names, su.covariance, ext);
  m.p = params_of(cal);
  fine_detail::NoiseScale& scale = m.scale;
  scale =
      fine_detail::NoiseScale{{su.variance_factors[0], su.variance_factors[1]}, su.position_factor};
  // The calibration's excluded sightings counted at the threshold in its
  // factors (CheckOptions::count_excluded): ν → ν + 2m, θ → θ (ν + m c)/(ν + 2m),
  // the stored covariance (at θ) with them.
  StoredUncertainty& sx = m.sx;
  sx = su;
  if (const ScaleInfo si = scale_info(su, opt.count_excluded); si.scale != 1.0) {
    m.excluded_scale = si.scale;
    scale.scale_by(si.scale);
    C0 *= si.scale;
    for (double& r : sx.redundancy) r *= si.grow;
    sx.position_redundancy *= si.grow;
    notes.push_back(fmt::format(
        "the calibration excluded {} sighting(s): counted at the exclusion threshold, its "
        "variance factors and covariance ×{:.3f}",
        su.excluded, si.scale));
  }
  Eigen::MatrixXd& Cx = m.Cx;
  Cx = C0;
  const double tol = deg_to_rad(fine_detail::kTermToleranceDeg);
  for (int i = 3; i < u; ++i)
    if (const auto id = mount_term_from_name(fp[static_cast<std::size_t>(i)].name);
        id && extra_term[static_cast<std::size_t>(*id)])
      Cx(i, i) = tol * tol;
  return m;
}

SightingTerms sighting_terms(const CheckModel& m, const fine_detail::Obs& o,
                             const Eigen::Matrix3d& R) {
  Eigen::Vector2d r;
  fine_detail::JacobianRows J;
  fine_detail::residual_and_jacobian(o, m.p, R, m.ext, r, J);
  const Eigen::Matrix2d W = o.W();
  SightingTerms t;
  t.A = W * J;
  t.e = W * r;
  // The sighting alone under its own covariance Σ_k + J_k C J_kᵀ.
  const Eigen::Matrix2d Winv = W.inverse();
  const Eigen::Matrix2d S = Winv * Winv.transpose() + J * m.C0 * J.transpose();
  t.normalized2 = r.dot(S.ldlt().solve(r));
  return t;
}

std::vector<CheckParameter> correction_of(const CheckModel& m, const Eigen::MatrixXd& F,
                                          const Eigen::VectorXd& b,
                                          std::optional<std::size_t>& moved_most,
                                          std::vector<std::string>& notes, Eigen::MatrixXd* P_out,
                                          Eigen::VectorXd* delta_out) {
  const int u = m.size();
  const Eigen::MatrixXd& C0 = m.C0;
  const Eigen::MatrixXd& Cx = m.Cx;
  const std::vector<FreeParameter>& fp = m.fp;
  const std::vector<bool>& extra_term = m.extra_term;
  std::vector<CheckParameter> out;
  moved_most.reset();
  // The correction: min |e + A δ|² + δᵀ Cx⁻¹ δ, δ = −P b, P = (I + Cx F)⁻¹ Cx.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(u, u);
  Eigen::MatrixXd P = (I + Cx * F).partialPivLu().solve(Cx);
  P = 0.5 * (P + P.transpose());
  const Eigen::VectorXd delta = -P * b;
  // Its spread when the calibration holds: Cov(b) = F + F C0 F.
  const Eigen::MatrixXd null_cov = P * (F + F * C0 * F) * P;
  // The sightings alone: −F⁻¹ b, when F is regular (on its unit-diagonal
  // scaling: the units mix).
  std::optional<Eigen::MatrixXd> Finv;
  {
    Eigen::VectorXd sc(u);
    bool ok = true;
    for (int i = 0; i < u; ++i) {
      ok = ok && F(i, i) > 0;
      sc[i] = F(i, i) > 0 ? 1.0 / std::sqrt(F(i, i)) : 0.0;
    }
    if (ok) {
      const Eigen::MatrixXd Fs = sc.asDiagonal() * F * sc.asDiagonal();
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Fs);
      if (es.eigenvalues().minCoeff() > 1e-10 * es.eigenvalues().maxCoeff())
        Finv = sc.asDiagonal() * es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() *
               es.eigenvectors().transpose() * sc.asDiagonal();
    }
    if (!Finv)
      notes.push_back(
          "the sightings alone do not determine every correction parameter: no step estimate");
  }
  const Eigen::VectorXd step = Finv ? Eigen::VectorXd(-*Finv * b) : Eigen::VectorXd();
  double best = -1;
  for (int i = 0; i < u; ++i) {
    const FreeParameter& f = fp[static_cast<std::size_t>(i)];
    CheckParameter cp;
    cp.name = f.name;
    cp.unit = f.unit;
    cp.moved = delta[i] * f.to_unit;
    cp.sigma = std::sqrt(std::max(0.0, P(i, i))) * std::abs(f.to_unit);
    cp.prior_sigma = std::sqrt(std::max(0.0, Cx(i, i))) * std::abs(f.to_unit);
    const auto id = mount_term_from_name(f.name);
    cp.stored = !(id && extra_term[static_cast<std::size_t>(*id)]);
    const double s0 = null_cov(i, i);
    cp.z = Cx(i, i) > 0 && s0 > 1e-12 * Cx(i, i) ? delta[i] / std::sqrt(s0) : 0.0;
    if (Finv) {
      const double un = std::abs(f.to_unit);
      cp.step = step[i] * f.to_unit;
      cp.step_data_sigma = std::sqrt(std::max(0.0, (*Finv)(i, i))) * un;
      cp.step_sigma = std::sqrt(std::max(0.0, (*Finv)(i, i) + C0(i, i))) * un;
    }
    if (std::abs(cp.z) > best && Cx(i, i) > 0) {
      best = std::abs(cp.z);
      moved_most = out.size();
    }
    out.push_back(cp);
  }
  if (best <= 0) moved_most.reset();
  if (P_out) *P_out = P;
  if (delta_out) *delta_out = delta;
  return out;
}

}  // namespace check_detail

CheckResult check_calibration(const Calibration& cal, const StoredUncertainty& su,
                              const std::vector<Sighting>& sightings, const CheckOptions& opt) {
  refuse_coarse(cal, "check");
  if (sightings.size() < 3)
    throw InputError(fmt::format("check: {} sightings; at least 3 are needed", sightings.size()));
  CheckResult out;
  out.level = opt.level;
  out.sightings = sightings.size();
  out.noise_source = su.noise_source;
  if (su.noise_source == "default")
    out.notes.push_back("the calibration has no noise figures: the default noise model is used");
  if (su.names.empty())
    out.notes.push_back("the calibration has no covariance: it is taken as exact");

  check_detail::CheckModel m = check_detail::check_model(cal, su, opt, out.notes);
  out.excluded_scale = m.excluded_scale;
  const int u = m.size();
  const FreeSet& ext = m.ext;
  const Eigen::MatrixXd& C0 = m.C0;
  const Params& p = m.p;
  const fine_detail::NoiseScale& scale = m.scale;
  const StoredUncertainty& sx = m.sx;

  fine_detail::FineProblem prob(
      fine_detail::prepare(sightings, su.noise_given, cal.latency_s, cal.lever_arm_i_m),
      su.noise_given);
  prob.whiten(p, scale);
  const ObsList& obs = prob.sightings();
  const Eigen::Matrix3d R = p.R();

  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(u, u);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(u);
  double e2 = 0;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const check_detail::SightingTerms t = check_detail::sighting_terms(m, obs[k], R);
    F += t.A.transpose() * t.A;
    b += t.A.transpose() * t.e;
    e2 += t.e.squaredNorm();
    out.ids.emplace_back(obs.id(k));
    out.normalized2.push_back(t.normalized2);
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(u, u);
  // (Σ + J C Jᵀ)⁻¹ = Σ⁻¹ − Σ⁻¹ J (I + C F)⁻¹ C Jᵀ Σ⁻¹ (Woodbury, C may be singular).
  const Eigen::MatrixXd G0 = (I + C0 * F).partialPivLu().solve(C0);
  out.chi2 = std::max(0.0, e2 - b.dot(G0 * b));
  out.dof = 2 * static_cast<int>(obs.size());
  out.noise_dof = noise_dof(obs, sx, scale);
  if (std::isinf(out.noise_dof)) {
    out.statistic = "chi2";
    out.value = out.chi2;
    chi2_verdict(out.chi2, out.dof, opt.level, out.p_value, out.threshold);
    out.threshold_chi2 = out.threshold;
  } else {
    out.statistic = "F";
    out.value = out.chi2 / out.dof;
    out.p_value = f_upper_tail(out.value, out.dof, out.noise_dof);
    out.threshold = f_quantile_upper(opt.level, out.dof, out.noise_dof);
    out.threshold_chi2 = out.threshold * out.dof;
  }
  out.holds = out.p_value >= opt.level;

  Eigen::MatrixXd P;
  Eigen::VectorXd delta;
  out.correction = check_detail::correction_of(m, F, b, out.moved_most, out.notes, &P, &delta);
  Eigen::Vector2d r;
  fine_detail::JacobianRows J;

  // Pointing over the domain.
  if (su.domain_el_deg && su.domain_az_deg) {
    out.domain_el_deg = *su.domain_el_deg;
    out.domain_az_deg = *su.domain_az_deg;
    out.domain_from_file = true;
  }
  const std::vector<AzElDeg> grid =
      domain_grid(out.domain_el_deg, out.domain_az_deg, opt.grid_el, opt.grid_az);
  double s_stored = 0, s_shift = 0, s_now = 0, worst = 0;
  std::size_t n_grid = 0;
  for (const AzElDeg& g : grid) {
    Sighting s;
    s.id = "grid";
    s.encoder = g;
    try {
      s.target_n = display(cal, Attitude{}, g);
    } catch (const ModelError&) {
      continue;  // out of the mount's reach
    }
    const fine_detail::Obs o = fine_detail::prepare_one(s, su.noise_given, 0.0, cal.lever_arm_i_m,
                                                        fine_detail::Movable{false, false});
    fine_detail::residual_and_jacobian(o, p, R, ext, r, J);
    const double shift2 = (J * delta).squaredNorm();
    const double now_var = (J * P * J.transpose()).trace();
    s_stored += (J * C0 * J.transpose()).trace();
    s_shift += shift2;
    s_now += shift2 + now_var;
    worst = std::max(worst, std::sqrt(shift2));
    ++n_grid;
  }
  if (n_grid) {
    const double n = static_cast<double>(n_grid);
    out.pointing_stored_sigma_deg = rad_to_deg(std::sqrt(s_stored / n));
    out.pointing_shift_rms_deg = rad_to_deg(std::sqrt(s_shift / n));
    out.pointing_now_rms_deg = rad_to_deg(std::sqrt(s_now / n));
    out.pointing_shift_max_deg = rad_to_deg(worst);
  }
  if (!out.domain_from_file)
    out.notes.push_back(
        "the calibration states no pointing domain: elevations 0° to 80°, every azimuth taken");
  return out;
}

CompareResult compare_calibrations(const Calibration& a, const StoredUncertainty& ua,
                                   const Calibration& b, const StoredUncertainty& ub, int grid_el,
                                   int grid_az) {
  refuse_coarse(a, "compare");
  refuse_coarse(b, "compare");
  CompareResult out;
  // The parameters compared: the rotation, every term fitted or non-zero
  // in either, the latency and the lever arm when either has them.
  auto in = [](const StoredUncertainty& s, const std::string& n) {
    return std::find(s.names.begin(), s.names.end(), n) != s.names.end();
  };
  struct Row {
    std::string name, unit;
    double va, vb;
  };
  std::vector<Row> rows;
  {
    const Eigen::Quaterniond qa(a.T_i_t), qb(b.T_i_t);
    const Eigen::Quaterniond dq = qa * qb.conjugate();
    const Eigen::Vector3d v = dq.vec();
    const double nv = v.norm();
    // exp([δθ]×) = T_A T_Bᵀ (the quaternion's sign chosen for the short way).
    const double sgn = dq.w() < 0 ? -1.0 : 1.0;
    const Eigen::Vector3d d =
        nv > 0 ? Eigen::Vector3d(2.0 * std::atan2(nv, sgn * dq.w()) * sgn * v / nv)
               : Eigen::Vector3d::Zero();
    const char* names[3] = {"rot_x", "rot_y", "rot_z"};
    for (int c = 0; c < 3; ++c) rows.push_back({names[c], "deg", rad_to_deg(d[c]), 0.0});
  }
  for (const auto& def : kMountTermTable) {
    const double va = a.mount[def.id], vb = b.mount[def.id];
    if (va != 0 || vb != 0 || in(ua, def.name) || in(ub, def.name))
      rows.push_back({def.name, "deg", rad_to_deg(va), rad_to_deg(vb)});
  }
  if (a.latency_s != 0 || b.latency_s != 0 || in(ua, "latency_s") || in(ub, "latency_s"))
    rows.push_back({"latency_s", "s", a.latency_s, b.latency_s});
  const char* lever[3] = {"lever_x_m", "lever_y_m", "lever_z_m"};
  if (a.lever_arm_i_m != b.lever_arm_i_m || in(ua, "lever_x_m") || in(ub, "lever_x_m"))
    for (int c = 0; c < 3; ++c)
      rows.push_back({lever[c], "m", a.lever_arm_i_m[c], b.lever_arm_i_m[c]});

  const int n = static_cast<int>(rows.size());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  // Each covariance with its excluded sightings counted (as check does), and
  // kept apart for the noise scales' shares below.
  const std::array<ScaleInfo, 2> info{scale_info(ua, true), scale_info(ub, true)};
  std::array<Eigen::MatrixXd, 2> Cp{Eigen::MatrixXd::Zero(n, n), Eigen::MatrixXd::Zero(n, n)};
  for (int which = 0; which < 2; ++which) {
    const StoredUncertainty* s = which == 0 ? &ua : &ub;
    out.excluded_scale[static_cast<std::size_t>(which)] =
        info[static_cast<std::size_t>(which)].scale;
    std::vector<int> at(s->names.size(), -1);
    for (std::size_t j = 0; j < s->names.size(); ++j)
      for (int i = 0; i < n; ++i)
        if (rows[static_cast<std::size_t>(i)].name == s->names[j]) at[j] = i;
    for (std::size_t j = 0; j < s->names.size(); ++j)
      for (std::size_t k = 0; k < s->names.size(); ++k)
        if (at[j] >= 0 && at[k] >= 0)
          Cp[static_cast<std::size_t>(which)](at[j], at[k]) +=
              info[static_cast<std::size_t>(which)].scale *
              s->covariance(static_cast<int>(j), static_cast<int>(k));
    C += Cp[static_cast<std::size_t>(which)];
  }
  Eigen::VectorXd d(n);
  std::vector<int> tested;
  for (int i = 0; i < n; ++i) {
    const Row& rw = rows[static_cast<std::size_t>(i)];
    CompareParameter cp;
    cp.name = rw.name;
    cp.unit = rw.unit;
    cp.a = rw.va;
    cp.b = rw.vb;
    cp.diff = i < 3 ? rw.va : rw.va - rw.vb;
    if (i < 3) cp.a = cp.diff, cp.b = 0.0;
    d[i] = cp.diff;
    cp.sigma = std::sqrt(std::max(0.0, C(i, i)));
    if (cp.sigma > 0) {
      cp.z = cp.diff / cp.sigma;
      tested.push_back(i);
    } else if (cp.diff != 0) {
      out.notes.push_back(
          fmt::format("{} differs by {:.6g} {} but neither file gives it a σ: "
                      "not in the test",
                      cp.name, cp.diff, cp.unit));
    }
    out.parameters.push_back(cp);
  }
  // χ² under the pseudo-inverse, on the unit-diagonal scaling (the units mix).
  const int m = static_cast<int>(tested.size());
  if (m > 0) {
    Eigen::MatrixXd Cs(m, m);
    Eigen::VectorXd ds(m);
    for (int i = 0; i < m; ++i) {
      const double si = std::sqrt(C(tested[i], tested[i]));
      ds[i] = d[tested[i]] / si;
      for (int j = 0; j < m; ++j)
        Cs(i, j) = C(tested[i], tested[j]) / (si * std::sqrt(C(tested[j], tested[j])));
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Cs);
    const double top = es.eigenvalues().maxCoeff();
    Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(m, m);
    for (int i = 0; i < m; ++i) {
      const double l = es.eigenvalues()[i];
      if (!(l > 1e-10 * top)) continue;
      const double y = es.eigenvectors().col(i).dot(ds);
      out.chi2 += y * y / l;
      pinv += es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose() / l;
      ++out.dof;
    }
    // The noise scales are estimates: each file's share w of the sum, on
    // the same scaling, gives Satterthwaite's ν = 1 / Σ w² / ν_X.
    double acc = 0;
    for (int which = 0; which < 2 && out.dof > 0; ++which) {
      Eigen::MatrixXd M(m, m);
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j)
          M(i, j) = Cp[static_cast<std::size_t>(which)](tested[i], tested[j]) /
                    std::sqrt(C(tested[i], tested[i]) * C(tested[j], tested[j]));
      const double w = (pinv * M).trace() / out.dof;
      const double nu = info[static_cast<std::size_t>(which)].nu;
      if (std::isfinite(nu) && w > 0) acc += w * w / nu;
    }
    if (acc > 0) out.noise_dof = 1.0 / acc;
    if (out.dof < m)
      out.notes.push_back(fmt::format(
          "the sum of the covariances is singular: χ² over its rank {} of {} parameters", out.dof,
          m));
  }
  if (m == 0)
    out.notes.push_back("neither calibration gives a σ to any parameter: nothing is tested");
  if (out.dof > 0 && std::isfinite(out.noise_dof)) {
    out.statistic = "F";
    out.value = out.chi2 / out.dof;
    out.p_value = f_upper_tail(out.value, out.dof, out.noise_dof);
    out.threshold = f_quantile_upper(kCheckLevel, out.dof, out.noise_dof);
    out.threshold_chi2 = out.threshold * out.dof;
  } else {
    out.value = out.chi2;
    chi2_verdict(out.chi2, out.dof, kCheckLevel, out.p_value, out.threshold);
    out.threshold_chi2 = out.threshold;
  }
  out.consistent = out.dof == 0 || out.p_value >= kCheckLevel;
  for (int which = 0; which < 2; ++which)
    if (info[static_cast<std::size_t>(which)].scale != 1.0)
      out.notes.push_back(fmt::format(
          "{} excluded {} sighting(s): counted at the exclusion threshold, its covariance ×{:.3f}",
          which == 0 ? "A" : "B", (which == 0 ? ua : ub).excluded,
          info[static_cast<std::size_t>(which)].scale));

  const StoredUncertainty* dom = ua.domain_el_deg && ua.domain_az_deg   ? &ua
                                 : ub.domain_el_deg && ub.domain_az_deg ? &ub
                                                                        : nullptr;
  if (dom) {
    out.domain_el_deg = *dom->domain_el_deg;
    out.domain_az_deg = *dom->domain_az_deg;
    out.domain_from_file = true;
  } else {
    out.notes.push_back(
        "neither calibration states a pointing domain: elevations 0° to 80°, every azimuth taken");
  }
  double sum2 = 0;
  std::size_t cnt = 0;
  for (const AzElDeg& g : domain_grid(out.domain_el_deg, out.domain_az_deg, grid_el, grid_az)) {
    // The LOS of the same encoder reading in frame i under each.
    const Eigen::Vector3d la = a.T_i_t.transpose() * a.mount.los_from_encoder(g);
    const Eigen::Vector3d lb = b.T_i_t.transpose() * b.mount.los_from_encoder(g);
    const double ang = rad_to_deg(std::atan2(la.cross(lb).norm(), la.dot(lb)));
    sum2 += ang * ang;
    ++cnt;
    if (ang > out.pointing_max_deg || cnt == 1) {
      out.pointing_max_deg = ang;
      out.worst_az_deg = g.az_deg;
      out.worst_el_deg = g.el_deg;
    }
  }
  if (cnt) out.pointing_rms_deg = std::sqrt(sum2 / static_cast<double>(cnt));
  return out;
}

nlohmann::ordered_json check_detail::parameter_json(const CheckParameter& p) {
  using oj = nlohmann::ordered_json;
  return {{"name", p.name},
          {"unit", p.unit},
          {"moved", p.moved},
          {"sigma", p.sigma},
          {"z", p.z},
          {"step", p.step ? oj(*p.step) : oj(nullptr)},
          {"step_sigma", p.step_sigma ? oj(*p.step_sigma) : oj(nullptr)}};
}

nlohmann::ordered_json check_detail::moved_most_json(const std::vector<CheckParameter>& correction,
                                                     const std::optional<std::size_t>& moved_most) {
  return moved_most ? parameter_json(correction[*moved_most]) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json to_json(const CheckResult& r) {
  using oj = nlohmann::ordered_json;
  oj j;
  j["verdict"] = r.holds ? "holds" : "recalibrate";
  j["exit_status"] = r.holds ? 0 : 3;
  j["sightings"] = r.sightings;
  j["test"] = {{"statistic", r.statistic},
               {"value", r.value},
               {"chi2", r.chi2},
               {"dof", r.dof},
               {"noise_dof", std::isinf(r.noise_dof) ? oj(nullptr) : oj(r.noise_dof)},
               {"p_value", r.p_value},
               {"level", r.level},
               {"threshold", r.threshold},
               {"threshold_chi2", r.threshold_chi2},
               {"noise", r.noise_source},
               {"excluded_scale", r.excluded_scale}};
  oj corr = oj::array();
  for (const CheckParameter& p : r.correction)
    corr.push_back({{"name", p.name},
                    {"unit", p.unit},
                    {"moved", p.moved},
                    {"sigma", p.sigma},
                    {"z", p.z},
                    {"prior_sigma", p.prior_sigma},
                    {"stored", p.stored},
                    {"step", p.step ? oj(*p.step) : oj(nullptr)},
                    {"step_sigma", p.step_sigma ? oj(*p.step_sigma) : oj(nullptr)},
                    {"step_data_sigma", p.step_data_sigma ? oj(*p.step_data_sigma) : oj(nullptr)}});
  j["correction"] = corr;
  j["moved_most"] = check_detail::moved_most_json(r.correction, r.moved_most);
  j["pointing"] = {{"stored_sigma_deg", r.pointing_stored_sigma_deg},
                   {"shift_rms_deg", r.pointing_shift_rms_deg},
                   {"shift_max_deg", r.pointing_shift_max_deg},
                   {"now_rms_deg", r.pointing_now_rms_deg},
                   {"domain",
                    {{"elevation_deg", {r.domain_el_deg[0], r.domain_el_deg[1]}},
                     {"azimuth_deg", {r.domain_az_deg[0], r.domain_az_deg[1]}},
                     {"from_calibration", r.domain_from_file}}}};
  oj rows = oj::array();
  for (std::size_t k = 0; k < r.ids.size(); ++k)
    rows.push_back({{"id", r.ids[k]}, {"normalized2", r.normalized2[k]}});
  j["residuals"] = rows;
  j["notes"] = r.notes;
  return j;
}

nlohmann::ordered_json to_json(const CompareResult& r) {
  using oj = nlohmann::ordered_json;
  oj j;
  j["verdict"] = r.consistent ? "consistent" : "different";
  j["test"] = {{"statistic", r.statistic},
               {"value", r.value},
               {"chi2", r.chi2},
               {"dof", r.dof},
               {"noise_dof", std::isinf(r.noise_dof) ? oj(nullptr) : oj(r.noise_dof)},
               {"p_value", r.p_value},
               {"level", r.level},
               {"threshold", r.threshold},
               {"threshold_chi2", r.threshold_chi2},
               {"excluded_scale", {r.excluded_scale[0], r.excluded_scale[1]}}};
  oj ps = oj::array();
  for (const CompareParameter& p : r.parameters)
    ps.push_back({{"name", p.name},
                  {"unit", p.unit},
                  {"a", p.a},
                  {"b", p.b},
                  {"diff", p.diff},
                  {"sigma", p.sigma},
                  {"z", p.z ? oj(*p.z) : oj(nullptr)}});
  j["parameters"] = ps;
  j["pointing"] = {{"max_deg", r.pointing_max_deg},
                   {"rms_deg", r.pointing_rms_deg},
                   {"worst_encoder_deg", {{"az", r.worst_az_deg}, {"el", r.worst_el_deg}}},
                   {"domain",
                    {{"elevation_deg", {r.domain_el_deg[0], r.domain_el_deg[1]}},
                     {"azimuth_deg", {r.domain_az_deg[0], r.domain_az_deg[1]}},
                     {"from_calibration", r.domain_from_file}}}};
  j["notes"] = r.notes;
  return j;
}

}  // namespace tcal
