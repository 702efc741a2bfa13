// The fine calibration's problem: prepared sightings, parameter blocks,
// residuals, whitening and one Ceres solve (fine_problem.hpp).
#include "fine_problem.hpp"

#include <ceres/dynamic_autodiff_cost_function.h>
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/rotation.hpp"
#include "tcal/wahba.hpp"

namespace tcal::fine_detail {

Terms Obs::nan_terms() {
  Terms t;
  t.fill(std::numeric_limits<double>::quiet_NaN());
  return t;
}

const Obs::Measured& Obs::measured(const Terms& terms) const {
  if (terms == cached_terms_) return cached_;
  cached_terms_ = terms;
  if (std::all_of(terms.begin(), terms.end(), [](double t) { return t == 0.0; })) {
    // Ideal turntable: w = u(A, E), ∂u/∂A = cos E e_az, ∂u/∂E = e_el (eq. 4).
    mount_los(terms.data(), az, el, cached_.w.data());
    cached_.dw.col(0) = std::cos(el) * E.row(0).transpose();
    cached_.dw.col(1) = E.row(1).transpose();
    return cached_;
  }
  using Jet = ceres::Jet<double, 2>;
  std::array<Jet, kMountTermCount> tj;
  for (int k = 0; k < kMountTermCount; ++k) tj[k] = Jet(terms[k]);
  Jet w[3];
  mount_los(tj.data(), Jet(az, 0), Jet(el, 1), w);
  for (int r = 0; r < 3; ++r) {
    cached_.w[r] = w[r].a;
    cached_.dw(r, 0) = w[r].v[0];
    cached_.dw(r, 1) = w[r].v[1];
  }
  return cached_;
}

namespace {

/// u_i = T(−H, P, R) u_n (eq. 7) and its derivatives in H, P, R (rad).
Eigen::Matrix<double, 3, 3> attitude_sensitivity(const Attitude& a, const Vec3& u_n) {
  using Jet = ceres::Jet<double, 3>;
  const Jet H(deg_to_rad(a.heading_deg), 0), P(deg_to_rad(a.pitch_deg), 1),
      R(deg_to_rad(a.roll_deg), 2);
  const Eigen::Matrix<Jet, 3, 3> T = euler_to_matrix_t(Jet(-H), P, R);
  Eigen::Matrix<double, 3, 3> G;
  for (int r = 0; r < 3; ++r) {
    const Jet v = T(r, 0) * u_n[0] + T(r, 1) * u_n[1] + T(r, 2) * u_n[2];
    for (int c = 0; c < 3; ++c) G(r, c) = v.v[c];
  }
  return G;
}

}  // namespace

namespace {

/// u_i, G and the east/up basis of `o` at latency `tau` and lever arm `L`.
void set_direction(Obs& o, double tau, const Vec3& L) {
  const Attitude att = attitude_at(*o.s, tau);
  const Mat3 T_n_i = T_n_i_from_attitude(att);
  Vec3 u_n = o.v_n;
  if (o.near) u_n = (o.v_n + T_n_i.transpose() * (o.lever0_i - L)).normalized();
  o.u_i = T_n_i * u_n;
  const double A = std::atan2(u_n.x(), u_n.y());
  const Vec3 east_n(std::cos(A), -std::sin(A), 0);
  const Vec3 up_n = east_n.cross(u_n);  // unit, towards the zenith
  o.G << attitude_sensitivity(att, u_n), T_n_i * east_n, T_n_i * up_n;
}

}  // namespace

std::vector<Obs> prepare(const std::vector<Sighting>& sightings, const NoiseModel& nm,
                         double latency_s, const Vec3& lever_arm_i_m) {
  std::vector<Obs> obs;
  obs.reserve(sightings.size());
  for (const auto& s : sightings) {
    if (!s.encoder || !s.target_n)
      throw InputError("sighting " + s.id + " (line " + std::to_string(s.line) +
                       ") lacks an encoder reading or a target");
    Obs o;
    o.s = &s;
    o.att_rad = {deg_to_rad(s.attitude.heading_deg), deg_to_rad(s.attitude.pitch_deg),
                 deg_to_rad(s.attitude.roll_deg)};
    if (s.ins_rate_deg_s) o.rate_rad_s = *s.ins_rate_deg_s * deg_to_rad(1.0);
    const Vec3 u_n = direction_from_azel_rad(deg_to_rad(s.target_n->az_deg),
                                             deg_to_rad(s.target_n->el_deg));
    // The range makes the lever arm matter; a star's or a body's has none.
    o.near = s.range_m.has_value();
    o.v_n = o.near ? *s.range_m * u_n : u_n;
    o.lever0_i = lever_arm_i_m;
    set_direction(o, latency_s, lever_arm_i_m);
    o.az = deg_to_rad(s.encoder->az_deg);
    o.el = deg_to_rad(s.encoder->el_deg);
    o.E << std::cos(o.az), -std::sin(o.az), 0,  //
        -std::sin(o.el) * std::sin(o.az), -std::sin(o.el) * std::cos(o.az), std::cos(o.el);
    o.sigma_target = s.range_m ? std::sqrt(2.0) * nm.position_m / *s.range_m
                               : deg_to_rad(nm.target_angle_deg);
    obs.push_back(o);
  }
  return obs;
}

void refresh_directions(std::vector<Obs>& obs, const Params& p) {
  const Vec3 L(p.lever_i_m[0], p.lever_i_m[1], p.lever_i_m[2]);
  for (auto& o : obs) set_direction(o, p.latency_s, L);
}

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

Eigen::Vector2d residual_of(const Obs& o, const Mat3& R, const Terms& terms) {
  return o.E * (R * o.u_i - o.measured(terms).w);
}

double normalized2(const Obs& o, const Mat3& R, const Terms& terms) {
  return (o.W * residual_of(o, R, terms)).squaredNorm();
}

namespace {

/// Σ of the residual under the noise model, by group: each error source
/// moves the predicted LOS by R·∂u_i (INS attitude, target) or the measured
/// one by ∂w (encoders), projected on the tangent basis; the tracker adds σ²·I.
std::array<Eigen::Matrix2d, kNoiseGroups> group_covariances(const Obs& o, const Mat3& R,
                                                            const Terms& terms,
                                                            const NoiseModel& nm) {
  std::array<Eigen::Matrix2d, kNoiseGroups> Q{Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero()};
  const Eigen::Matrix<double, 2, 5> J = o.E * R * o.G;
  const double sigma[5] = {deg_to_rad(nm.heading_deg), deg_to_rad(nm.pitch_deg),
                           deg_to_rad(nm.roll_deg), o.sigma_target, o.sigma_target};
  for (int j = 0; j < 5; ++j)
    Q[j < 3 ? kInsGroup : kLosGroup] += (J.col(j) * J.col(j).transpose()) * (sigma[j] * sigma[j]);
  Q[kLosGroup] += Eigen::Matrix2d::Identity() * std::pow(deg_to_rad(nm.tracking_deg), 2);
  const Eigen::Matrix2d Jw = o.E * o.measured(terms).dw;
  Q[kLosGroup] += Jw * Jw.transpose() * std::pow(deg_to_rad(nm.encoder_deg), 2);
  return Q;
}

}  // namespace

void rescale_whitening(std::vector<Obs>& obs, const NoiseScale& scale) {
  for (auto& o : obs) {
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    for (int g = 0; g < kNoiseGroups; ++g) S += scale.theta[g] * o.Q[g];
    const Eigen::LLT<Eigen::Matrix2d> llt(S);
    if (llt.info() != Eigen::Success || !(S.determinant() > 0))
      throw ModelError("the noise model gives a zero variance; make some noise figure positive");
    o.W = llt.matrixL().solve(Eigen::Matrix2d::Identity());
  }
}

void update_whitening(std::vector<Obs>& obs, const Params& p, const NoiseModel& nm,
                      const NoiseScale& scale) {
  const Mat3 R = p.R();
  for (auto& o : obs) o.Q = group_covariances(o, R, p.terms, nm);
  rescale_whitening(obs, scale);
}

namespace {

/// Whitened residual with the packed block (fitted terms, latency, lever
/// arm; FreeSet): fixed parameters are constants, so their derivatives are
/// never formed.
struct SightingCost {
  const Obs* o;
  const Params* fixed;
  const FreeSet* fitted;
  template <typename T>
  bool operator()(T const* const* params, T* out) const {
    std::array<T, kMountTermCount> terms;
    int k = 0;
    for (int j = 0; j < kMountTermCount; ++j)
      terms[j] = fitted->terms[j] ? params[1][k++] : T(fixed->terms[j]);
    Eigen::Matrix<T, 3, 1> u;
    if (fitted->moves_direction()) {
      const T tau = fitted->latency ? params[1][k++] : T(fixed->latency_s);
      T lever[3];
      for (int c = 0; c < 3; ++c) lever[c] = fitted->lever_arm ? params[1][k + c] : T(fixed->lever_i_m[c]);
      u = direction_i(*o, tau, lever);
    } else {
      u = o->u_i.cast<T>();
    }
    T r[2];
    residual_t(*o, u, params[0], terms.data(), r);
    out[0] = o->W(0, 0) * r[0] + o->W(0, 1) * r[1];
    out[1] = o->W(1, 0) * r[0] + o->W(1, 1) * r[1];
    return true;
  }
};

/// The cost when no mount term is fitted: the measured LOS is a constant
/// (cached per sighting), so only the rotation is differentiated.
struct RotationCost {
  const Obs* o;
  Vec3 w;
  template <typename T>
  bool operator()(const T* q, T* out) const {
    const Eigen::Quaternion<T> Q(q[3], q[0], q[1], q[2]);
    const Eigen::Matrix<T, 3, 1> d = Q * o->u_i.cast<T>() - w.cast<T>();
    const T r0 = o->E.row(0).cast<T>().dot(d), r1 = o->E.row(1).cast<T>().dot(d);
    out[0] = o->W(0, 0) * r0 + o->W(0, 1) * r1;
    out[1] = o->W(1, 0) * r0 + o->W(1, 1) * r1;
    return true;
  }
};

std::vector<double> packed_block(const Params& p, const FreeSet& fitted) {
  std::vector<double> v;
  for (int j = 0; j < kMountTermCount; ++j)
    if (fitted.terms[j]) v.push_back(p.terms[j]);
  if (fitted.latency) v.push_back(p.latency_s);
  if (fitted.lever_arm) v.insert(v.end(), p.lever_i_m.begin(), p.lever_i_m.end());
  return v;
}

void unpack_block(const std::vector<double>& v, const FreeSet& fitted, Params& p) {
  int k = 0;
  for (int j = 0; j < kMountTermCount; ++j)
    if (fitted.terms[j]) p.terms[j] = v[k++];
  if (fitted.latency) p.latency_s = v[k++];
  if (fitted.lever_arm)
    for (int c = 0; c < 3; ++c) p.lever_i_m[c] = v[k++];
}

ceres::Solver::Options solver_options() {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  // 1e-12 rad ≈ 2e-7″ is far below any sensor; tighter tolerances only make
  // Ceres chase rounding noise in sums of many residuals.
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  return so;
}

/// Covariance of the blocks in their tangent spaces (size n), or an empty
/// matrix when Ceres finds it singular.
Eigen::MatrixXd tangent_covariance(ceres::Problem& problem, const std::vector<const double*>& blocks,
                                   int n) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;  // pseudo-inverse; rank deficiency shows as warnings upstream
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  if (!covariance.Compute(blocks, &problem)) return {};
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> full(n, n);
  covariance.GetCovarianceMatrixInTangentSpace(blocks, full.data());
  return full;
}

}  // namespace

Eigen::MatrixXd residual_jacobian(const Obs& o, const Params& p, const FreeSet& fitted) {
  std::vector<double> packed = packed_block(p, fitted);
  const int nt = static_cast<int>(packed.size());
  // Unwhitened: the identity whitening of a copy.
  Obs plain = o;
  plain.W.setIdentity();
  SightingCost cost{&plain, &p, &fitted};
  ceres::DynamicAutoDiffCostFunction<SightingCost, 8> f(&cost, ceres::DO_NOT_TAKE_OWNERSHIP);
  f.AddParameterBlock(4);
  f.AddParameterBlock(std::max(nt, 1));
  f.SetNumResiduals(2);
  if (nt == 0) packed.push_back(0.0);  // a block of one unused value
  const double* params[2] = {p.q.data(), packed.data()};
  Eigen::Matrix<double, 2, 4, Eigen::RowMajor> Jq;
  Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor> Jt(2, std::max(nt, 1));
  double* jac[2] = {Jq.data(), Jt.data()};
  double r[2];
  f.Evaluate(params, r, jac);
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
  ceres::EigenQuaternionManifold().PlusJacobian(p.q.data(), plus.data());
  Eigen::MatrixXd J(2, 3 + nt);
  J.leftCols(3) = Jq * plus;
  if (nt > 0) J.rightCols(nt) = Jt;
  return J;
}

SolverStatus solve(std::vector<Obs>& obs, const std::vector<bool>& mask, const FreeSet& fitted,
                   bool robust_loss, Params& p, Eigen::MatrixXd* cov, bool optimize) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one loss serves every block
  ceres::Problem problem(po);
  ceres::CauchyLoss cauchy(3.0);
  ceres::LossFunction* loss = robust_loss ? &cauchy : nullptr;
  std::vector<double> packed = packed_block(p, fitted);
  const int nt = static_cast<int>(packed.size());
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (!mask[k]) continue;
    if (nt == 0) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationCost, 2, 4>(
                                   new RotationCost{&obs[k], obs[k].measured(p.terms).w}),
                               loss, p.q.data());
    } else {
      auto* f = new ceres::DynamicAutoDiffCostFunction<SightingCost, 8>(
          new SightingCost{&obs[k], &p, &fitted});
      f->AddParameterBlock(4);
      f->AddParameterBlock(nt);
      f->SetNumResiduals(2);
      problem.AddResidualBlock(f, loss, p.q.data(), packed.data());
    }
  }
  problem.SetManifold(p.q.data(), new ceres::EigenQuaternionManifold);
  SolverStatus status{true, 0, "covariance only"};
  if (optimize) {
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options(), &problem, &summary);
    status.converged = summary.termination_type == ceres::CONVERGENCE ||
                       summary.termination_type == ceres::USER_SUCCESS;
    status.iterations = static_cast<int>(summary.iterations.size());
    status.message = summary.message;
    unpack_block(packed, fitted, p);
  }
  if (cov) {
    std::vector<const double*> blocks = {p.q.data()};
    if (nt > 0) blocks.push_back(packed.data());
    *cov = tangent_covariance(problem, blocks, 3 + nt);
  }
  // After the covariance: the cost functions point into the sightings.
  if (optimize && fitted.moves_direction()) refresh_directions(obs, p);
  return status;
}

Mat3 weighted_svd_rotation(const std::vector<Obs>& obs, const std::vector<std::size_t>& idx,
                           const Terms& terms, bool* ok) {
  std::vector<Vec3> a, b;
  std::vector<double> w;
  for (std::size_t k : idx) {
    a.push_back(obs[k].u_i);
    b.push_back(obs[k].measured(terms).w);
    // Weight ∝ 1/σ² of the sighting: trace of the whitening gives Σ⁻¹'s trace.
    w.push_back((obs[k].W.transpose() * obs[k].W).trace() / 2);
  }
  const WahbaSolution s = wahba_svd(a, b, w);
  if (ok) *ok = s.ok;
  return s.R;
}

void fill_residuals(FineResult& out, const std::vector<Obs>& obs, const Fit& f) {
  out.residuals.clear();
  double sum2 = 0;
  out.chi2 = 0;
  out.used = 0;
  const Mat3 R = f.p.R();
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Eigen::Vector2d r = residual_of(obs[k], R, f.p.terms);
    SightingResidual sr;
    sr.id = obs[k].s->id;
    sr.line = obs[k].s->line;
    sr.az_deg = rad_to_deg(r[0]);
    sr.el_deg = rad_to_deg(r[1]);
    sr.total_deg = rad_to_deg(r.norm());
    sr.normalized = (obs[k].W * r).norm();
    sr.outlier = !f.inlier[k];
    if (f.inlier[k]) {
      sum2 += r.squaredNorm();
      out.chi2 += sr.normalized * sr.normalized;
      ++out.used;
    }
    out.residuals.push_back(sr);
  }
  out.excluded = obs.size() - out.used;
  out.rms_deg = out.used ? rad_to_deg(std::sqrt(sum2 / out.used)) : 0.0;
}

std::vector<std::size_t> indices_of(const std::vector<bool>& mask) {
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < mask.size(); ++k)
    if (mask[k]) idx.push_back(k);
  return idx;
}

bool has_rates(const std::vector<Obs>& obs) {
  return std::any_of(obs.begin(), obs.end(), [](const Obs& o) { return o.s->ins_rate_deg_s.has_value(); });
}

int count_fitted(const TermMask& m) { return static_cast<int>(std::count(m.begin(), m.end(), true)); }

}  // namespace tcal::fine_detail
