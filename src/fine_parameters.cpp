// What the fine calibration estimates (fine_parameters.hpp).
#include "fine_parameters.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/rotation.hpp"
#include "tcal/wahba.hpp"

namespace tcal::fine_detail {

Params start_params(const FineOptions& opt) {
  Params p;
  p.terms = opt.mount_seed.term_rad;
  p.latency_s = opt.latency_s.value_or(0.0);
  for (int c = 0; c < 3; ++c) p.lever_i_m[c] = opt.lever_arm_i_m[c];
  return p;
}

void Params::set_R(const Mat3& R) {
  Eigen::Quaterniond Q(R);
  Q.normalize();
  q = {Q.x(), Q.y(), Q.z(), Q.w()};
}

namespace {
constexpr const char* kLeverNames[3] = {"lever_x_m", "lever_y_m", "lever_z_m"};
}

std::vector<FreeParameter> free_parameters(const FreeSet& fitted) {
  const double rot = rad_to_deg(kTangentToRotation);
  std::vector<FreeParameter> f = {
      {"T_i_t", "rot_x", "deg", rot}, {"T_i_t", "rot_y", "deg", rot}, {"T_i_t", "rot_z", "deg", rot}};
  for (const auto& d : kMountTermTable)
    if (fitted.terms[static_cast<int>(d.id)]) f.push_back({"mount", d.name, "deg", rad_to_deg(1.0)});
  if (fitted.latency) f.push_back({"time", "latency_s", "s", 1.0});
  if (fitted.lever_arm)
    for (const char* n : kLeverNames) f.push_back({"lever_arm", n, "m", 1.0});
  return f;
}

ParameterSet parameter_set(const Params& p, const FreeSet& fitted, const Eigen::MatrixXd& cov,
                           bool with_time, bool with_lever) {
  ParameterSet set;
  const std::vector<FreeParameter> free = free_parameters(fitted);
  const int n = static_cast<int>(free.size());
  set.covariance = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n && cov.rows() == n; ++a)
    for (int b = 0; b < n; ++b) set.covariance(a, b) = cov(a, b) * free[a].to_unit * free[b].to_unit;
  auto sigma = [&](int k) { return std::sqrt(std::max(set.covariance(k, k), 0.0)); };
  for (int k = 0; k < 3; ++k) set.parameters.push_back({"T_i_t", free[k].name, "deg", 0.0, sigma(k), true});
  int k = 3;
  for (const auto& d : kMountTermTable) {
    const bool f = fitted.terms[static_cast<int>(d.id)];
    const double value = rad_to_deg(p.terms[static_cast<int>(d.id)]);
    set.parameters.push_back({"mount", d.name, "deg", value, f ? sigma(k) : 0.0, f});
    k += f;
  }
  if (with_time || fitted.latency) {
    set.parameters.push_back(
        {"time", "latency_s", "s", p.latency_s, fitted.latency ? sigma(k) : 0.0, fitted.latency});
    k += fitted.latency;
  }
  if (with_lever || fitted.lever_arm)
    for (int c = 0; c < 3; ++c)
      set.parameters.push_back({"lever_arm", kLeverNames[c], "m", p.lever_i_m[c],
                                fitted.lever_arm ? sigma(k + c) : 0.0, fitted.lever_arm});
  return set;
}

Params plus(const Params& p, const Eigen::VectorXd& delta, const FreeSet& fitted) {
  Params out = p;
  const Vec3 dq = delta.head<3>();
  const double nd = dq.norm();
  if (nd > 0) {
    const Vec3 s = std::sin(nd) / nd * dq;
    const Eigen::Quaterniond dqq(std::cos(nd), s.x(), s.y(), s.z());
    Eigen::Quaterniond q = dqq * Eigen::Quaterniond(p.q[3], p.q[0], p.q[1], p.q[2]);
    q.normalize();
    out.q = {q.x(), q.y(), q.z(), q.w()};
  }
  int k = 3;
  for (int j = 0; j < kMountTermCount; ++j)
    if (fitted.terms[j]) out.terms[j] += delta[k++];
  if (fitted.latency) out.latency_s += delta[k++];
  if (fitted.lever_arm)
    for (int c = 0; c < 3; ++c) out.lever_i_m[c] += delta[k++];
  return out;
}

TermPrior term_prior(const FineOptions& opt) {
  TermPrior pr;
  pr.mean = opt.mount_seed.term_rad;
  for (int t = 0; t < kMountTermCount; ++t) {
    const double s = opt.term_prior_deg[t];
    pr.sigma[t] = std::isfinite(s) && s > 0 ? deg_to_rad(s) : 0.0;
  }
  return pr;
}

}  // namespace tcal::fine_detail
