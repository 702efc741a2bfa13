// Levenberg–Marquardt on normal equations (levenberg_marquardt.hpp).
#include "tcal/levenberg_marquardt.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "tcal/error.hpp"

namespace tcal {

std::string_view termination_name(Termination t) {
  switch (t) {
    case Termination::convergence:
      return "convergence";
    case Termination::no_convergence:
      return "no_convergence";
    case Termination::failure:
      return "failure";
  }
  return "failure";
}

bool SolverOptions::IsValid(std::string* why) const {
  const auto no = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  // Written so that NaN fails each test.
  if (!(max_iterations >= 1)) return no("max_iterations must be at least 1");
  if (!(min_damping > 0)) return no("min_damping must be > 0");
  if (!(initial_damping >= min_damping)) return no("initial_damping must be >= min_damping");
  if (!(max_damping > initial_damping && std::isfinite(max_damping)))
    return no("max_damping must be finite and > initial_damping");
  if (!(diagonal_floor > 0 && diagonal_floor <= 1)) return no("diagonal_floor must be in (0, 1]");
  if (!(step_tolerance >= 0 && std::isfinite(step_tolerance)))
    return no("step_tolerance must be finite and >= 0");
  if (!(small_step >= step_tolerance && std::isfinite(small_step)))
    return no("small_step must be finite and >= step_tolerance");
  if (!(small_step_damping >= 0 && std::isfinite(small_step_damping)))
    return no("small_step_damping must be finite and >= 0");
  if (!(cost_tolerance >= 0 && cost_tolerance < 1)) return no("cost_tolerance must be in [0, 1)");
  return true;
}

LevenbergMarquardtStrategy::LevenbergMarquardtStrategy(const SolverOptions& options)
    : options_(options), mu_(options.initial_damping) {}

Eigen::VectorXd LevenbergMarquardtStrategy::step(const NormalEquations& ne) const {
  Eigen::MatrixXd A = ne.H;
  A.diagonal() +=
      mu_ * ne.H.diagonal().cwiseMax(options_.diagonal_floor * ne.H.diagonal().maxCoeff());
  // LDLᵀ: H + μD is positive definite for μ > 0 whatever H's rank; a step
  // that is not finite anyway is the failure minimize() reports.
  return A.ldlt().solve(-ne.g);
}

void LevenbergMarquardtStrategy::accepted(double rho) {
  mu_ *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
  mu_ = std::max(mu_, options_.min_damping);
  nu_ = 2.0;
}

bool LevenbergMarquardtStrategy::rejected() {
  mu_ *= nu_;
  nu_ *= 2.0;
  return mu_ <= options_.max_damping;
}

SolverStatus minimize(NormalEquationProblem& problem, NormalEquations& ne,
                      const SolverOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("solver options: " + why);
  const auto stop = [](Termination t, int iterations, std::string message) {
    return SolverStatus{t, iterations, std::move(message)};
  };
  LevenbergMarquardtStrategy lm(options);
  SolverStatus status =
      stop(Termination::no_convergence, 0,
           fmt::format("no convergence in {} iterations", options.max_iterations));
  for (int it = 0; it < options.max_iterations; ++it) {
    status.iterations = it + 1;
    // LDLᵀ takes a NaN pivot for a zero one and returns a finite step:
    // equations that are not finite must stop here, not "converge".
    if (!std::isfinite(ne.cost) || !ne.g.allFinite() || !ne.H.allFinite())
      return stop(Termination::failure, it + 1, "normal equations not finite");
    if (!(ne.cost > 0) || ne.g.lpNorm<Eigen::Infinity>() == 0.0)
      return stop(Termination::convergence, it + 1, "zero cost or gradient");
    const Eigen::VectorXd delta = lm.step(ne);
    if (!delta.allFinite()) return stop(Termination::failure, it + 1, "singular normal equations");
    const double size = delta.lpNorm<Eigen::Infinity>();
    if (size <= options.step_tolerance)
      return stop(Termination::convergence, it + 1,
                  fmt::format("step below {:g}", options.step_tolerance));
    if (size <= options.small_step && lm.damping() <= options.small_step_damping) {
      // At the minimum already (a fit started from its own solution, as the
      // robust rounds and the covariance do): the normal equations of the
      // start stand for the end's. Where a confirming pass would have
      // refused the step (the cost's rounding), the result differs by it.
      problem.step(delta);
      return stop(Termination::convergence, it + 1,
                  fmt::format("step below {:g} (at the minimum)", options.small_step));
    }
    // The trial's cost and its normal equations in one evaluation: steps
    // are nearly always accepted.
    NormalEquations at_trial = problem.evaluate(delta);
    const double c1 = at_trial.cost;
    const double predicted = -(ne.g.dot(delta) + 0.5 * delta.dot(ne.H * delta));
    if (c1 < ne.cost) {
      const double decrease = ne.cost - c1;
      problem.step(delta);
      ne = std::move(at_trial);
      lm.accepted(predicted > 0 ? decrease / predicted : 1.0);
      // Gauss–Newton converges at least linearly here: after a step of
      // 1e-11 the rest is below 1e-12.
      if (decrease <= options.cost_tolerance * c1 || size <= options.small_step)
        return stop(Termination::convergence, it + 1,
                    fmt::format("step below {:g} or relative cost decrease below {:g}",
                                options.small_step, options.cost_tolerance));
    } else {
      // A step this small that does not lower the cost is rounding: more
      // damping would only shrink it (each try is a pass over the data).
      if (!lm.rejected() || size <= options.small_step)
        return stop(Termination::convergence, it + 1,
                    "no step lowers the cost (minimum to rounding)");
    }
  }
  return status;
}

}  // namespace tcal
