// Diagnostics of the fine calibration: refusals and warnings on the
// geometry before the fit, and on correlations and χ² after it.
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/error.hpp"

namespace tcal::fine_detail {
namespace {

/// Largest angle between the directions `dir(o)` (unit vectors) of the
/// sightings: the farthest from the first, then the farthest from that one,
/// a 2-approximation of the diameter in O(N). The farthest is the least
/// cosine: no trig a sighting (at 10⁶ sightings the atan2 of each angle
/// cost a fifth of a second).
template <typename Dir>
double spread_deg(const ObsList& obs, const Dir& dir) {
  auto farthest = [&](const Vec3& from) {
    double least = 2;
    Vec3 arg = from;
    for (const auto& o : obs) {
      const Vec3 d = dir(o);
      const double c = from.dot(d);
      if (c < least) least = c, arg = d;
    }
    return std::pair{angle_between_deg(from, arg), arg};
  };
  const auto [d1, far1] = farthest(dir(obs.front()));
  return std::max(d1, farthest(far1).first);
}

}  // namespace

/// Largest angle between the sightings' encoder directions (2-approximation).
double encoder_spread_deg(const ObsList& obs) {
  return spread_deg(obs, [](const Obs& o) {
    return Vec3(o.cos_el * o.sin_az, o.cos_el * o.cos_az, o.sin_el);  // eq. 4
  });
}

void check_geometry(const ObsList& obs, const AttitudeSpan& span,
                    std::vector<std::string>& warnings) {
  const double separation_deg = spread_deg(obs, [](const Obs& o) { return o.u_i; });
  const double enc = encoder_spread_deg(obs);
  if (enc < 0.1 && separation_deg >= 0.1)
    throw ModelError(fmt::format(
        "the turntable never moved: every encoder reading lies within {:.4f}° while the targets "
        "span {:.2f}° in the INS frame; no rotation maps the one onto the other (check the "
        "encoder columns)",
        enc, separation_deg));
  if (separation_deg < 0.1)
    throw ModelError(fmt::format(
        "fewer than two distinct directions: all sightings lie within {:.4f}° of each other in "
        "the INS frame, so the rotation about that direction is not determined; change the "
        "vehicle heading or the target between sightings",
        separation_deg));
  if (separation_deg < 5.0)
    warnings.push_back(fmt::format(
        "weak geometry: the sightings span only {:.2f}° in the INS frame (near-parallel "
        "directions); the rotation about their mean direction is poorly determined",
        separation_deg));
  if (span.spread_deg < 0.01)
    warnings.push_back(
        "all sightings at one vehicle attitude: INS attitude errors are not averaged out");
}

namespace {
double rms_residual_rad(const ObsList& obs, const Fit& f) {
  const Mat3 R = f.p.R();
  double s = 0;
  std::size_t c = 0;
  for (std::size_t k = 0; k < obs.size(); ++k)
    if (f.inlier[k]) s += residual_of(obs[k], R, f.p.terms).squaredNorm(), ++c;
  return c ? std::sqrt(s / c) : 0.0;
}
}  // namespace

std::pair<double, double> elevation_span_deg(const ObsList& obs) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& o : obs) lo = std::min(lo, o.el), hi = std::max(hi, o.el);
  return {rad_to_deg(lo), rad_to_deg(hi)};
}

void refuse_hopeless(const ObsList& obs, const Fit& f, bool noise_given) {
  const std::size_t n = obs.size();
  // Self-calibration can explain anything as noise: residuals this far
  // beyond the figures given are not a noisy calibration but none.
  constexpr double kMaxFactor = 30.0;
  const double worst = std::sqrt(std::max(f.scale.theta[kInsGroup], f.scale.theta[kLosGroup]));
  if (worst > kMaxFactor)
    throw ModelError(fmt::format(
        "the sightings agree with no rotation: their residuals are {:.0f}× the noise figures "
        "(RMS {:.3f}°); pure noise, wrong targets or mixed-up columns? If the sensors really "
        "are that noisy, give their figures (--noise, --sigma-*)",
        worst, rad_to_deg(rms_residual_rad(obs, f))));
  const std::size_t used = std::count(f.inlier.begin(), f.inlier.end(), true);
  const int u = f.fitted.count();
  if (2 * std::max(used, f.consensus) < n + 1 && n > 2)
    throw ModelError(fmt::format(
        "no consensus: the best rotation explains only {} of the {} sightings ({} after the "
        "fit); a calibration needs most sightings to agree (wrong targets, a clock offset or "
        "mixed-up columns?{})",
        f.consensus, n, used,
        noise_given ? " With --given-noise, noise figures far too small do this too" : ""));
  if (static_cast<int>(2 * used) - u < 1)
    throw ModelError(fmt::format(
        "{} parameters cannot be estimated from {} numbers ({} sightings): fit fewer terms or "
        "add sightings",
        u, 2 * used, used));
  check_identifiable(obs, f.p, f.fitted, f.inlier, &f.prior);
}

void check_identifiable(const ObsList& obs, const Params& p, const FreeSet& fitted,
                        const std::vector<bool>& inlier, const TermPrior* prior) {
  // Information matrix of the fitted parameters, scaled to unit diagonal:
  // a near-zero eigenvalue is a combination the sightings do not determine.
  const auto free = free_parameters(fitted);
  const int u = static_cast<int>(free.size());
  const std::vector<bool> mask = inlier.empty() ? std::vector<bool>(obs.size(), true) : inlier;
  NormalEquations ne = normal_equations(obs, mask, p, fitted, false);
  // What "empty" means is the data's scale: a tight prior on one term
  // would otherwise make every other row look empty.
  const double top = ne.H.diagonal().maxCoeff();
  if (prior) add_prior(ne, p, fitted, *prior);
  const Eigen::MatrixXd& N = ne.H;
  const Eigen::VectorXd d = N.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd Nc = d.asDiagonal() * N * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Nc);
  const bool empty_row = (N.diagonal().array() <= 1e-14 * top).any();
  if (es.eigenvalues()[0] > 1e-8 && !empty_row) return;
  std::string names;
  const Eigen::VectorXd v = es.eigenvectors().col(0);
  for (int j = 0; j < u; ++j)
    if ((!empty_row && std::abs(v[j]) > 0.2) || N(j, j) <= 1e-14 * top)
      names += (names.empty() ? "" : ", ") + free[j].name;
  throw ModelError("the sightings do not determine " + names +
                   " (rank-deficient design): spread the targets in azimuth and elevation, or "
                   "fit fewer terms");
}

void fit_warnings(FineResult& out) {
  const ParameterSet& ps = out.parameters;
  const Eigen::MatrixXd corr = ps.correlation();
  const std::vector<std::string> names = ps.fitted_names();
  for (int a = 3; a < corr.rows(); ++a)
    for (int b = 0; b < a; ++b)
      if (std::abs(corr(a, b)) > 0.95)
        out.warnings.push_back(fmt::format(
            "{} and {} cannot be separated by these sightings (correlation {:+.3f}); spread "
            "the targets in elevation",
            names[a], names[b], corr(a, b)));
  if (ps.covariance.rows() >= 3) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(out.rotation_covariance());
    const double worst = rad_to_deg(std::sqrt(std::max(es.eigenvalues().maxCoeff(), 0.0)));
    if (worst > 0.05)
      out.warnings.push_back(fmt::format(
          "weak geometry: the rotation is determined only to {:.3f}° (1σ) about its weakest axis",
          worst));
  }
  if (out.dof > 0) {
    const double red = out.chi2 / out.dof;
    if (red > 3.0)
      out.warnings.push_back(fmt::format(
          "residuals are {:.1f}× larger than the noise model predicts (reduced chi2 {:.2f}); the "
          "reported uncertainties are too small unless the noise figures are raised",
          std::sqrt(red), red));
    else if (red < 0.2 && out.used > 10)
      out.warnings.push_back(fmt::format(
          "residuals are much smaller than the noise model predicts (reduced chi2 {:.2f}); the "
          "reported uncertainties are pessimistic",
          red));
  }
  if (!out.status.converged()) out.warnings.push_back("the solver did not report convergence");
}

}  // namespace tcal::fine_detail
