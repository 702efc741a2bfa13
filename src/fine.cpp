#include "tcal/fine.hpp"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/wahba.hpp"

namespace tcal {

FineMethod parse_fine_method(const std::string& s) {
  if (s == "paper" || s == "eq11") return FineMethod::paper;
  if (s == "svd") return FineMethod::svd;
  if (s == "ml" || s == "default") return FineMethod::ml;
  throw InputError("--method: expected paper, svd or ml, got '" + s + "'");
}

const char* to_string(FineMethod m) {
  switch (m) {
    case FineMethod::paper: return "paper";
    case FineMethod::svd: return "svd";
    case FineMethod::ml: return "ml";
  }
  return "?";
}

Eigen::Matrix3d eq11_matrix(const std::array<Eigen::Vector3d, 3>& t,
                            const std::array<Eigen::Vector3d, 3>& i) {
  Eigen::Matrix3d Mt, Mi;
  for (int k = 0; k < 3; ++k) {
    Mt.col(k) = t[k];
    Mi.col(k) = i[k];
  }
  const double det = Mi.determinant();
  if (!(std::abs(det) > 1e-12))
    throw ModelError(fmt::format(
        "eq. 11: the three INS-frame directions are coplanar (det = {:.3g}); change the target "
        "or the vehicle attitude between sightings",
        det));
  return Mt * Mi.inverse();
}

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

using Terms = std::array<double, kMountTermCount>;

/// One sighting prepared for the fit.
struct Obs {
  const Sighting* s = nullptr;
  Vec3 u_i;                 // target direction in i: T_n_i u_n
  /// ∂u_i per radian of INS heading, pitch, roll, and of the target moved
  /// east and up on the sky: fixed by the data, so computed once.
  Eigen::Matrix<double, 3, 5> G;
  double az = 0, el = 0;    // encoder readings, rad
  Eigen::Matrix<double, 2, 3> E;  // rows: tangent basis (az, el) at the measured LOS
  double sigma_target = 0;  // rad, each axis on the sky
  Eigen::Matrix2d W = Eigen::Matrix2d::Identity();  // whitening: W Σ Wᵀ = I

  /// The measured LOS under `terms` and its derivatives in encoder az, el,
  /// cached for the last terms asked for: the fit evaluates them for fixed
  /// terms far more often than the terms change, and each costs trig.
  struct Measured {
    Vec3 w = Vec3::Zero();
    Eigen::Matrix<double, 3, 2> dw = Eigen::Matrix<double, 3, 2>::Zero();
  };
  const Measured& measured(const Terms& terms) const;

 private:
  mutable Terms cached_terms_{NAN, NAN, NAN, NAN};
  mutable Measured cached_;
};

const Obs::Measured& Obs::measured(const Terms& terms) const {
  if (terms == cached_terms_) return cached_;
  cached_terms_ = terms;
  mount_los(terms.data(), az, el, cached_.w.data());
  if (std::all_of(terms.begin(), terms.end(), [](double t) { return t == 0.0; })) {
    // Ideal turntable: ∂u/∂A = cos E e_az, ∂u/∂E = e_el (eq. 4).
    cached_.dw.col(0) = std::cos(el) * E.row(0).transpose();
    cached_.dw.col(1) = E.row(1).transpose();
  } else {
    constexpr double h = 1e-6;  // central differences, error ~1e-12 relative
    Vec3 p, m;
    mount_los(terms.data(), az + h, el, p.data());
    mount_los(terms.data(), az - h, el, m.data());
    cached_.dw.col(0) = (p - m) / (2 * h);
    mount_los(terms.data(), az, el + h, p.data());
    mount_los(terms.data(), az, el - h, m.data());
    cached_.dw.col(1) = (p - m) / (2 * h);
  }
  return cached_;
}

/// Parameters: T_i_t as an Eigen quaternion (x, y, z, w) and the mount terms.
struct Params {
  std::array<double, 4> q{0, 0, 0, 1};
  std::array<double, kMountTermCount> terms{};
  Mat3 R() const { return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix(); }
  void set_R(const Mat3& R) {
    Eigen::Quaterniond Q(R);
    Q.normalize();
    q = {Q.x(), Q.y(), Q.z(), Q.w()};
  }
};

/// Residual (tangent plane at the measured LOS), unwhitened, radians; the
/// generic form for Ceres' automatic differentiation.
template <typename T>
void residual(const Obs& o, const T* q, const T* terms, T* r) {
  const Eigen::Quaternion<T> Q(q[3], q[0], q[1], q[2]);
  const Eigen::Matrix<T, 3, 1> v = Q * o.u_i.cast<T>();
  T w[3];
  mount_los(terms, T(o.az), T(o.el), w);
  const Eigen::Matrix<T, 3, 1> d(v[0] - w[0], v[1] - w[1], v[2] - w[2]);
  r[0] = o.E.row(0).cast<T>().dot(d);
  r[1] = o.E.row(1).cast<T>().dot(d);
}

struct SightingCost {
  const Obs* o;
  template <typename T>
  bool operator()(const T* q, const T* terms, T* out) const {
    T r[2];
    residual(*o, q, terms, r);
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

/// Residual of `o` for the rotation `R` = T_i_t and the mount terms.
Eigen::Vector2d residual_of(const Obs& o, const Mat3& R, const Terms& terms) {
  return o.E * (R * o.u_i - o.measured(terms).w);
}

/// Σ of the residual under the noise model: each error source moves the
/// predicted LOS by R·∂u_i (INS attitude, target) or the measured one by
/// ∂w (encoders), projected on the tangent basis; the tracker adds σ²·I.
Eigen::Matrix2d residual_covariance(const Obs& o, const Mat3& R, const Terms& terms,
                                    const NoiseModel& nm) {
  Eigen::Matrix2d S = Eigen::Matrix2d::Identity() * std::pow(deg_to_rad(nm.tracking_deg), 2);
  const Eigen::Matrix<double, 2, 5> J = o.E * R * o.G;
  const double sigma[5] = {deg_to_rad(nm.heading_deg), deg_to_rad(nm.pitch_deg),
                           deg_to_rad(nm.roll_deg), o.sigma_target, o.sigma_target};
  for (int j = 0; j < 5; ++j) S += (J.col(j) * J.col(j).transpose()) * (sigma[j] * sigma[j]);
  const Eigen::Matrix2d Jw = o.E * o.measured(terms).dw;
  S += Jw * Jw.transpose() * std::pow(deg_to_rad(nm.encoder_deg), 2);
  return S;
}

void update_whitening(std::vector<Obs>& obs, const Params& p, const NoiseModel& nm) {
  const Mat3 R = p.R();
  for (auto& o : obs) {
    const Eigen::Matrix2d S = residual_covariance(o, R, p.terms, nm);
    const Eigen::LLT<Eigen::Matrix2d> llt(S);
    if (llt.info() != Eigen::Success || !(S.determinant() > 0))
      throw ModelError("the noise model gives a zero variance; make some noise figure positive");
    o.W = llt.matrixL().solve(Eigen::Matrix2d::Identity());
  }
}

double normalized2(const Obs& o, const Mat3& R, const Terms& terms) {
  return (o.W * residual_of(o, R, terms)).squaredNorm();
}

std::vector<Obs> prepare(const std::vector<Sighting>& sightings, const NoiseModel& nm) {
  std::vector<Obs> obs;
  obs.reserve(sightings.size());
  for (const auto& s : sightings) {
    if (!s.encoder || !s.target_n)
      throw InputError("sighting " + s.id + " (line " + std::to_string(s.line) +
                       ") lacks an encoder reading or a target");
    Obs o;
    o.s = &s;
    const Mat3 T_n_i = T_n_i_from_attitude(s.attitude);
    const double A = deg_to_rad(s.target_n->az_deg), E = deg_to_rad(s.target_n->el_deg);
    const Vec3 u_n = direction_from_azel_rad(A, E);
    o.u_i = T_n_i * u_n;
    const Vec3 east_n(std::cos(A), -std::sin(A), 0);
    const Vec3 up_n = east_n.cross(u_n);  // unit, towards the zenith
    // Attitude sensitivities by central differences (the attitude enters
    // through eq. 7's trig; h = 1e-6 rad keeps the error at ~1e-12 relative).
    constexpr double h = 1e-6;
    const double hd = rad_to_deg(h);
    const Attitude& a = s.attitude;
    auto d_att = [&](double dH, double dP, double dR) -> Vec3 {
      const Mat3 plus = T_n_i_from_attitude({a.heading_deg + dH, a.pitch_deg + dP, a.roll_deg + dR});
      const Mat3 minus = T_n_i_from_attitude({a.heading_deg - dH, a.pitch_deg - dP, a.roll_deg - dR});
      const Vec3 up = plus * u_n, down = minus * u_n;
      return (up - down) / (2 * h);
    };
    o.G << d_att(hd, 0, 0), d_att(0, hd, 0), d_att(0, 0, hd), T_n_i * east_n, T_n_i * up_n;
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

WahbaSolution weighted_svd(const std::vector<Obs>& obs, const std::vector<std::size_t>& idx,
                           const std::array<double, kMountTermCount>& terms) {
  std::vector<Vec3> a, b;
  std::vector<double> w;
  for (std::size_t k : idx) {
    a.push_back(obs[k].u_i);
    b.push_back(obs[k].measured(terms).w);
    // Weight ∝ 1/σ² of the sighting: trace of the whitening gives Σ⁻¹'s trace.
    w.push_back((obs[k].W.transpose() * obs[k].W).trace() / 2);
  }
  return wahba_svd(a, b, w);
}

struct Fit {
  Params p;
  std::vector<bool> inlier;
  bool converged = true;
  double chi2 = 0;         // over the inliers
  double capped_chi2 = 0;  // Σ min(d², cut) over all: comparable across fits
  int iterations = 0;
  Eigen::MatrixXd cov;  // tangent of q (3) then fitted terms
  bool cov_ok = false;
};

std::vector<std::size_t> indices_of(const std::vector<bool>& mask) {
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < mask.size(); ++k)
    if (mask[k]) idx.push_back(k);
  return idx;
}

/// Least squares (optionally with Cauchy loss) over the masked sightings.
/// With `optimize` false only the covariance at `p` is computed.
bool solve(const std::vector<Obs>& obs, const std::vector<bool>& mask,
           const std::array<bool, kMountTermCount>& fit_terms, bool robust_loss, Params& p,
           Eigen::MatrixXd* cov, bool optimize = true) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one loss serves every block
  ceres::Problem problem(po);
  ceres::CauchyLoss cauchy(3.0);
  ceres::LossFunction* loss = robust_loss ? &cauchy : nullptr;
  std::vector<int> fixed;
  for (int t = 0; t < kMountTermCount; ++t)
    if (!fit_terms[t]) fixed.push_back(t);
  const int nterms = kMountTermCount - static_cast<int>(fixed.size());
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (!mask[k]) continue;
    if (nterms == 0) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationCost, 2, 4>(
                                   new RotationCost{&obs[k], obs[k].measured(p.terms).w}),
                               loss, p.q.data());
    } else {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<SightingCost, 2, 4, kMountTermCount>(
              new SightingCost{&obs[k]}),
          loss, p.q.data(), p.terms.data());
    }
  }
  problem.SetManifold(p.q.data(), new ceres::EigenQuaternionManifold);
  if (nterms > 0 && !fixed.empty())
    problem.SetManifold(p.terms.data(), new ceres::SubsetManifold(kMountTermCount, fixed));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  // 1e-12 rad ≈ 2e-7″ is far below any sensor; tighter tolerances only make
  // Ceres chase rounding noise in sums of many residuals (more iterations
  // the more sightings).
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  bool ok = true;
  if (optimize) {
    ceres::Solve(so, &problem, &summary);
    ok = summary.termination_type == ceres::CONVERGENCE ||
         summary.termination_type == ceres::USER_SUCCESS;
  }
  if (cov) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;  // pseudo-inverse; rank deficiency shows as warnings upstream
    co.num_threads = 1;
    ceres::Covariance covariance(co);
    std::vector<const double*> blocks = {p.q.data()};
    if (nterms > 0) blocks.push_back(p.terms.data());
    cov->setZero(3 + nterms, 3 + nterms);
    if (covariance.Compute(blocks, &problem)) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> full(3 + nterms,
                                                                                   3 + nterms);
      covariance.GetCovarianceMatrixInTangentSpace(blocks, full.data());
      *cov = full;
    } else {
      cov->resize(0, 0);
    }
  }
  return ok;
}

/// Start of the robust fit: the pair of sightings whose two-direction SVD
/// rotation explains the most sightings (all pairs up to 60 sightings, else
/// 400 seeded random pairs; each candidate scored on at most 2000 sightings
/// spread evenly over the data, which keeps the start O(N)).
Params consensus_start(const std::vector<Obs>& obs, const Params& seed, double chi2_cut,
                       unsigned rng_seed) {
  const std::size_t n = obs.size();
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (n <= 60) {
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) pairs.emplace_back(a, b);
  } else {
    std::mt19937_64 rng(rng_seed);
    std::uniform_int_distribution<std::size_t> pick(0, n - 1);
    for (int k = 0; k < 400; ++k) {
      const std::size_t a = pick(rng), b = pick(rng);
      if (a != b) pairs.emplace_back(a, b);
    }
  }
  constexpr std::size_t kScored = 2000;
  const std::size_t stride = std::max<std::size_t>(1, n / kScored);
  Params best = seed;
  std::size_t best_count = 0;
  double best_cost = INFINITY;
  for (const auto& [a, b] : pairs) {
    if (obs[a].u_i.cross(obs[b].u_i).norm() < deg_to_rad(1.0)) continue;  // too parallel
    const WahbaSolution w = weighted_svd(obs, {a, b}, seed.terms);
    if (!w.ok) continue;
    Params p = seed;
    p.set_R(w.R);
    std::size_t count = 0;
    double cost = 0;
    for (std::size_t k = 0; k < n; k += stride) {
      const double d2 = normalized2(obs[k], w.R, seed.terms);
      if (d2 < chi2_cut) ++count;
      cost += std::min(d2, chi2_cut);
    }
    if (count > best_count || (count == best_count && cost < best_cost)) {
      best = p;
      best_count = count;
      best_cost = cost;
    }
  }
  return best;
}

struct Geometry {
  double max_separation_deg = 0;  // largest angle between INS-frame directions
  double attitude_spread_deg = 0;
};

Geometry geometry_of(const std::vector<Obs>& obs) {
  Geometry g;
  // The farthest direction from the first, then the farthest from that one:
  // a 2-approximation of the diameter in O(N).
  auto farthest = [&](const Vec3& from) {
    double best = -1;
    Vec3 arg = from;
    for (const auto& o : obs) {
      const double a = angle_between_deg(from, o.u_i);
      if (a > best) best = a, arg = o.u_i;
    }
    return std::pair{best, arg};
  };
  const auto [d1, far1] = farthest(obs.front().u_i);
  g.max_separation_deg = std::max(d1, farthest(far1).first);
  const Attitude& a0 = obs.front().s->attitude;
  for (const auto& o : obs) {
    const Attitude& a = o.s->attitude;
    g.attitude_spread_deg =
        std::max({g.attitude_spread_deg, std::abs(azimuth_difference_deg(a.heading_deg, a0.heading_deg)),
                  std::abs(a.pitch_deg - a0.pitch_deg), std::abs(a.roll_deg - a0.roll_deg)});
  }
  return g;
}

/// Jacobian of eq. 3's angles, and of the LOS of each sighting, with
/// respect to the manifold tangent of q (same Plus as the solver uses).
Eigen::Matrix3d euler_jacobian(const Params& p) {
  ceres::EigenQuaternionManifold m;
  Eigen::Matrix3d J;
  constexpr double h = 1e-7;
  for (int k = 0; k < 3; ++k) {
    double d[3] = {0, 0, 0};
    Params pp = p, pm = p;
    d[k] = h;
    m.Plus(p.q.data(), d, pp.q.data());
    d[k] = -h;
    m.Plus(p.q.data(), d, pm.q.data());
    const EulerRad ep = matrix_to_euler(pp.R()), em = matrix_to_euler(pm.R());
    J(0, k) = wrap_pm_pi_rad(ep.alpha_rad - em.alpha_rad) / (2 * h);
    J(1, k) = (ep.beta_rad - em.beta_rad) / (2 * h);
    J(2, k) = wrap_pm_pi_rad(ep.gamma_rad - em.gamma_rad) / (2 * h);
  }
  return J;
}

/// Tangent δθ of Ceres' quaternion Plus maps to a rotation of 2δθ applied
/// on the left (q' = [cos|δ|, sin|δ| δ/|δ|] q): this factor turns the
/// tangent covariance into the covariance of the small rotation angle.
constexpr double kTangentToRotation = 2.0;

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

/// Number of sightings that pass the residual test under `p`.
std::size_t count_inliers(const std::vector<Obs>& obs, const Params& p, double cut) {
  const Mat3 R = p.R();
  std::size_t c = 0;
  for (const auto& o : obs) c += normalized2(o, R, p.terms) < cut;
  return c;
}

/// Robust or plain fit with a given set of fitted terms. Without `warm`, it
/// starts from the weighted SVD (or the consensus start when robust); with
/// `warm`, from that fit's parameters (term selection, where each candidate
/// differs from the current fit by one term).
Fit run_fit(std::vector<Obs>& obs, const FineOptions& opt,
            const std::array<bool, kMountTermCount>& fit_terms, bool ml,
            const Fit* warm = nullptr) {
  const std::size_t n = obs.size();
  Fit f;
  if (warm) {
    // Parameters only: the warm fit's inlier set was judged without the
    // candidate term, which makes good sightings look like outliers; the
    // Cauchy loss of the first round re-judges every sighting.
    f.p = warm->p;
    f.inlier.assign(n, true);
  } else {
    f.p.terms = opt.mount_seed.term_rad;
    f.inlier.assign(n, true);
    update_whitening(obs, f.p, opt.noise);
    std::vector<std::size_t> all(n);
    std::iota(all.begin(), all.end(), 0);
    f.p.set_R(weighted_svd(obs, all, f.p.terms).R);
    update_whitening(obs, f.p, opt.noise);
    if (opt.robust) {
      const Params cons = consensus_start(obs, f.p, opt.outlier_chi2, opt.seed);
      if (count_inliers(obs, cons, opt.outlier_chi2) > count_inliers(obs, f.p, opt.outlier_chi2))
        f.p = cons;
    }
  }
  for (int round = 0; round < 8; ++round) {
    update_whitening(obs, f.p, opt.noise);
    if (ml) {
      f.converged = solve(obs, f.inlier, fit_terms, opt.robust && round == 0, f.p, nullptr);
    } else {
      f.p.set_R(weighted_svd(obs, indices_of(f.inlier), f.p.terms).R);
    }
    if (!opt.robust) break;
    std::vector<bool> next(n);
    std::size_t kept = 0;
    const Mat3 R = f.p.R();
    for (std::size_t k = 0; k < n; ++k)
      kept += next[k] = normalized2(obs[k], R, f.p.terms) < opt.outlier_chi2;
    if (kept < 2) break;  // the noise model is far too tight: keep everyone
    if (next == f.inlier && round > 0) break;
    f.inlier = next;
  }
  update_whitening(obs, f.p, opt.noise);
  Eigen::MatrixXd cov;
  if (ml) f.converged = solve(obs, f.inlier, fit_terms, false, f.p, &cov) && f.converged;
  else solve(obs, f.inlier, fit_terms, false, f.p, &cov, /*optimize=*/false);
  f.cov = cov;
  f.cov_ok = cov.size() > 0;
  f.chi2 = f.capped_chi2 = 0;
  const Mat3 R = f.p.R();
  for (std::size_t k = 0; k < n; ++k) {
    const double d2 = normalized2(obs[k], R, f.p.terms);
    if (f.inlier[k]) f.chi2 += d2;
    f.capped_chi2 += opt.robust ? std::min(d2, opt.outlier_chi2) : d2;
  }
  return f;
}

int count_fitted(const std::array<bool, kMountTermCount>& m) {
  return static_cast<int>(std::count(m.begin(), m.end(), true));
}

}  // namespace

FineResult fine_calibrate(const std::vector<Sighting>& sightings, const FineOptions& opt) {
  FineResult out;
  out.method = opt.method;
  if (sightings.size() < 2)
    throw ModelError(fmt::format("fine calibration needs at least two sightings, got {}",
                                 sightings.size()));
  std::vector<Obs> obs = prepare(sightings, opt.noise);
  const Geometry g = geometry_of(obs);
  if (g.max_separation_deg < 0.1)
    throw ModelError(fmt::format(
        "fewer than two distinct directions: all sightings lie within {:.4f}° of each other in "
        "the INS frame, so the rotation about that direction is not determined; change the "
        "vehicle heading or the target between sightings",
        g.max_separation_deg));
  if (g.max_separation_deg < 5.0)
    out.warnings.push_back(fmt::format(
        "weak geometry: the sightings span only {:.2f}° in the INS frame (near-parallel "
        "directions); the rotation about their mean direction is poorly determined",
        g.max_separation_deg));
  if (g.attitude_spread_deg < 0.01)
    out.warnings.push_back(
        "all sightings at one vehicle attitude: INS attitude errors are not averaged out");

  if (opt.method == FineMethod::paper) {
    if (sightings.size() != 3)
      throw ModelError(fmt::format("--method paper (eq. 11) takes exactly three sightings, got {}",
                                   sightings.size()));
    std::array<Vec3, 3> t, i;
    for (int k = 0; k < 3; ++k) {
      t[k] = obs[k].measured(opt.mount_seed.term_rad).w;
      i[k] = obs[k].u_i;
    }
    const Mat3 M = eq11_matrix(t, i);
    out.eq11_matrix = M;
    out.eq11_orthogonality_error = orthogonality_error(M);
    Fit f;
    f.p.terms = opt.mount_seed.term_rad;
    f.p.set_R(nearest_rotation(M));
    f.inlier.assign(3, true);
    update_whitening(obs, f.p, opt.noise);
    out.calibration.T_i_t = f.p.R();
    out.calibration.mount.term_rad = f.p.terms;
    fill_residuals(out, obs, f);
    out.dof = 3;
    out.correlation = Eigen::MatrixXd::Identity(3, 3);
    out.parameter_names = {"rot_x", "rot_y", "rot_z"};
    return out;
  }

  const bool ml = opt.method == FineMethod::ml;
  std::array<bool, kMountTermCount> fit_terms{};
  if (opt.terms == TermSelection::all) fit_terms.fill(true);
  if (opt.terms == TermSelection::list) fit_terms = opt.term_list;
  if (!ml && count_fitted(fit_terms) > 0)
    throw InputError("mount terms are fitted by the ml method only (drop --terms or --method svd)");

  Fit f = run_fit(obs, opt, fit_terms, ml);
  if (opt.terms == TermSelection::automatic && ml) {
    // Forward selection: add the term that lowers the Bayesian information
    // criterion most, if it is also significant (|value| > 3σ); stop when
    // none qualifies. The χ² is capped per sighting at the outlier cut and
    // summed over all sightings, so fits that exclude different sightings
    // compare fairly (unmodelled terms make good sightings look like outliers).
    const double n_obs = 2.0 * static_cast<double>(obs.size());
    auto bic = [&](const Fit& x, int k) { return x.capped_chi2 + (3 + k) * std::log(n_obs); };
    double best_bic = bic(f, 0);
    out.term_selection_log.push_back(fmt::format("none: chi2 {:.2f}, BIC {:.2f}", f.capped_chi2, best_bic));
    while (true) {
      int best_term = -1;
      Fit best_fit;
      double cand_bic = best_bic;
      for (int t = 0; t < kMountTermCount; ++t) {
        if (fit_terms[t]) continue;
        auto trial = fit_terms;
        trial[t] = true;
        Fit x = run_fit(obs, opt, trial, true, &f);
        const int k = count_fitted(trial);
        const double b = bic(x, k);
        // Position of term t among the fitted ones in the covariance.
        int pos = 3;
        for (int u = 0; u < t; ++u) pos += trial[u];
        const double sigma = x.cov_ok ? std::sqrt(std::max(x.cov(pos, pos), 0.0)) : INFINITY;
        const double z = std::abs(x.p.terms[t] - opt.mount_seed.term_rad[t]) / sigma;
        out.term_selection_log.push_back(
            fmt::format("+{}: chi2 {:.2f}, BIC {:.2f}, |value|/sigma {:.1f}",
                        mount_term_name(static_cast<MountTerm>(t)), x.capped_chi2, b, z));
        if (b < cand_bic && z > 3.0) {
          cand_bic = b;
          best_term = t;
          best_fit = x;
        }
      }
      if (best_term < 0) break;
      fit_terms[best_term] = true;
      f = best_fit;
      best_bic = cand_bic;
    }
  }
  out.terms_fitted = fit_terms;
  out.converged = f.converged;
  out.calibration.T_i_t = f.p.R();
  out.calibration.mount.term_rad = f.p.terms;
  fill_residuals(out, obs, f);
  const int nterms = count_fitted(fit_terms);
  out.dof = static_cast<int>(2 * out.used) - 3 - nterms;
  if (out.used < 2) throw ModelError("fewer than two sightings pass the residual test");

  // Uncertainty: rotation (tangent → angle), eq. 3 angles, terms.
  out.parameter_names = {"rot_x", "rot_y", "rot_z"};
  for (int t = 0; t < kMountTermCount; ++t)
    if (fit_terms[t]) out.parameter_names.push_back(mount_term_name(static_cast<MountTerm>(t)));
  if (f.cov_ok) {
    const Eigen::Matrix3d Ct = f.cov.topLeftCorner(3, 3);
    out.rotation_covariance = kTangentToRotation * kTangentToRotation * Ct;
    const Eigen::Matrix3d Je = euler_jacobian(f.p);
    out.angles_covariance = Je * Ct * Je.transpose();
    int pos = 3;
    std::vector<int> where(kMountTermCount, -1);
    for (int t = 0; t < kMountTermCount; ++t)
      if (fit_terms[t]) where[t] = pos++;
    for (int a = 0; a < kMountTermCount; ++a)
      for (int b = 0; b < kMountTermCount; ++b)
        if (where[a] >= 0 && where[b] >= 0) out.terms_covariance(a, b) = f.cov(where[a], where[b]);
    const Eigen::VectorXd sd = f.cov.diagonal().cwiseMax(0).cwiseSqrt();
    out.correlation = f.cov;
    for (int a = 0; a < f.cov.rows(); ++a)
      for (int b = 0; b < f.cov.cols(); ++b)
        out.correlation(a, b) = (sd[a] > 0 && sd[b] > 0) ? f.cov(a, b) / (sd[a] * sd[b]) : 0.0;
    for (int a = 3; a < f.cov.rows(); ++a)
      for (int b = 0; b < a; ++b)
        if (std::abs(out.correlation(a, b)) > 0.95)
          out.warnings.push_back(fmt::format(
              "{} and {} cannot be separated by these sightings (correlation {:+.3f}); spread "
              "the targets in elevation",
              out.parameter_names[a], out.parameter_names[b], out.correlation(a, b)));
    // Predicted pointing error of the calibration at the sightings.
    ceres::EigenQuaternionManifold m;
    double acc = 0;
    std::size_t cnt = 0;
    constexpr double h = 1e-7;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!f.inlier[k]) continue;
      Eigen::MatrixXd J(2, f.cov.rows());
      for (int c = 0; c < f.cov.rows(); ++c) {
        Params pp = f.p, pm = f.p;
        if (c < 3) {
          double d[3] = {0, 0, 0};
          d[c] = h;
          m.Plus(f.p.q.data(), d, pp.q.data());
          d[c] = -h;
          m.Plus(f.p.q.data(), d, pm.q.data());
        } else {
          int t = 0, seen = 3;
          for (; t < kMountTermCount; ++t)
            if (fit_terms[t] && seen++ == c) break;
          pp.terms[t] += h;
          pm.terms[t] -= h;
        }
        J.col(c) = (residual_of(obs[k], pp.R(), pp.terms) - residual_of(obs[k], pm.R(), pm.terms)) /
                   (2 * h);
      }
      acc += (J * f.cov * J.transpose()).trace();
      ++cnt;
    }
    out.predicted_pointing_sigma_deg = cnt ? rad_to_deg(std::sqrt(acc / cnt)) : 0.0;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(out.rotation_covariance);
    const double worst = rad_to_deg(std::sqrt(std::max(es.eigenvalues().maxCoeff(), 0.0)));
    if (worst > 0.05)
      out.warnings.push_back(fmt::format(
          "weak geometry: the rotation is determined only to {:.3f}° (1σ) about its weakest axis",
          worst));
  } else {
    out.warnings.push_back("covariance could not be computed (rank-deficient geometry)");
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
  if (!out.converged) out.warnings.push_back("the solver did not report convergence");
  return out;
}

}  // namespace tcal
