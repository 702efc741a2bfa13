#pragma once
/// @file levenberg_marquardt.hpp
/// Levenberg–Marquardt on normal equations: the solver of the fine
/// calibration (fine.hpp), apart from what it solves.
///
/// Conventions: the problem owns a point x on a manifold and gives, at
/// x ⊞ δ, the normal equations of its least-squares cost F(x) = ½ Σ ρ(|e_k|²):
/// H = Σ ρ′ A_kᵀA_k (Gauss–Newton's information), g = Σ ρ′ A_kᵀe_k (the
/// gradient) and F, with δ in the tangent space at x (its own units: rad,
/// s, m). The solver never sees x; it proposes steps δ and asks the problem
/// to take them. One evaluation is one pass over the data, which at 10⁶
/// sightings is the whole cost of an iteration: the strategy is chosen to
/// spend as few as it can (an accepted step's equations are the next
/// iteration's; a step at the minimum is taken without a pass to confirm
/// it).
///
/// The trust-region strategy is Levenberg–Marquardt with Nielsen's update
/// of the damping μ (Nielsen 1999; Madsen, Nielsen & Tingleff 2004,
/// "Methods for non-linear least squares problems", §3.2): the step solves
/// (H + μ D) δ = −g, D the diagonal of H (floored), μ shrunk after a good
/// step by max(1/3, 1 − (2ρ − 1)³), ρ the gain ratio, and grown ν-fold after
/// a rejected one, ν doubling each time.

#include <Eigen/Core>
#include <string>

#include "tcal/solver_status.hpp"

namespace tcal {

/// The normal equations of a least-squares cost at one point:
/// H = Σ ρ′ AᵀA, g = Σ ρ′ Aᵀe, cost = ½ Σ ρ(|e|²) (for ρ(s) = s, ½ Σ|e|²).
/// Sums over the data add (`+=`), so that a pass can accumulate them in
/// chunks.
struct NormalEquations {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  double cost = 0;
  NormalEquations& operator+=(const NormalEquations& o) {
    H += o.H;
    g += o.g;
    cost += o.cost;
    return *this;
  }
};

/// The solver's settings. The defaults are the fine calibration's, chosen
/// for angles in radians with noise of 1e-6 … 1e-3 rad: every tolerance is
/// far below any sensor, so that the stopping rule never shows in a result.
struct SolverOptions {
  /// Iterations (steps tried, accepted or not) before giving up.
  int max_iterations = 100;
  /// μ₀, relative to the diagonal of H: a start close to Gauss–Newton,
  /// since the fine calibration starts near its minimum (the SVD start).
  double initial_damping = 1e-4;
  /// μ is kept above this after a good step (Nielsen's update can reach 0).
  double min_damping = 1e-12;
  /// A rejected step that takes μ above this stops the solve: no damped
  /// step lowers the cost, the minimum to rounding.
  double max_damping = 1e12;
  /// Floor of the damping's diagonal, relative to its largest element: a
  /// parameter the data barely see still gets damped.
  double diagonal_floor = 1e-6;
  /// A step whose largest element is at most this is the minimum (stop,
  /// step not taken).
  double step_tolerance = 1e-14;
  /// A step at most this, proposed at μ ≤ `small_step_damping`, is taken
  /// without the pass that would confirm it: at 10⁶ sightings such steps
  /// are the rounding of g, whose cost change no pass can tell from zero.
  /// An accepted step this small, or a rejected one, also stops the solve.
  double small_step = 1e-11;
  /// The damping below which a small step is Gauss–Newton's (taken as is).
  double small_step_damping = 1e-3;
  /// An accepted step that lowers the cost by at most this fraction stops
  /// the solve.
  double cost_tolerance = 1e-15;

  /// Whether the options can run; if not, `why` (if given) says which
  /// field is wrong and why. minimize() refuses invalid options.
  bool IsValid(std::string* why = nullptr) const;
};

/// What minimize() solves: a point the problem owns, moved only by steps.
class NormalEquationProblem {
 public:
  virtual ~NormalEquationProblem() = default;
  /// The normal equations at x ⊞ δ, x the current point; x is not moved.
  /// `delta` has the size of g.
  virtual NormalEquations evaluate(const Eigen::VectorXd& delta) = 0;
  /// x ← x ⊞ δ. When `delta` is the one evaluate() was last called with,
  /// the problem may keep the point it evaluated.
  virtual void step(const Eigen::VectorXd& delta) = 0;
};

/// The damping of Levenberg–Marquardt and its update: the trust-region
/// strategy apart from the loop.
class LevenbergMarquardtStrategy {
 public:
  explicit LevenbergMarquardtStrategy(const SolverOptions& options);
  /// The step (H + μ D) δ = −g, D = diag(H) floored at
  /// `diagonal_floor` × its largest element; non-finite when singular.
  Eigen::VectorXd step(const NormalEquations& ne) const;
  /// After a step that lowered the cost, with gain ratio `rho` (actual over
  /// predicted decrease): μ ← max(min_damping, μ max(1/3, 1 − (2ρ − 1)³)).
  void accepted(double rho);
  /// After a step that did not: μ ← μ ν, ν ← 2ν. Returns false when μ then
  /// exceeds max_damping (no damped step will lower the cost).
  bool rejected();
  double damping() const { return mu_; }

 private:
  SolverOptions options_;  // a copy: a strategy may outlive the options it was made with
  double mu_;
  double nu_ = 2.0;
};

/// Minimizes the problem's cost from its current point by
/// Levenberg–Marquardt. `ne` holds on entry the normal equations at the
/// start (evaluate() at δ = 0) and on exit those at the end, whose H gives
/// the covariance. Stops (Termination::convergence) at
/// - a zero cost or gradient;
/// - a step at most `step_tolerance` (not taken);
/// - a step at most `small_step` at μ ≤ `small_step_damping` (taken
///   unconfirmed: the result differs from a confirmed one by the step);
/// - an accepted step at most `small_step`, or that lowers the cost by at
///   most `cost_tolerance` of it;
/// - a rejected step at most `small_step`, or one that takes μ above
///   `max_damping` (the minimum to rounding);
/// and otherwise at `max_iterations` (no_convergence), or at normal
/// equations or a step that are not finite (failure). The message names the
/// criterion. Throws tcal::InputError for invalid options (IsValid()).
SolverStatus minimize(NormalEquationProblem& problem, NormalEquations& ne,
                      const SolverOptions& options = {});

}  // namespace tcal
