// Levenberg–Marquardt on normal equations (levenberg_marquardt.hpp): the
// solver against closed forms, on problems small enough to solve by hand.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "tcal/error.hpp"
#include "tcal/levenberg_marquardt.hpp"

namespace {

using tcal::minimize;
using tcal::NormalEquations;
using tcal::SolverOptions;
using tcal::Termination;

/// A Euclidean least-squares problem from its residual and Jacobian:
/// the normal equations by their definition, every evaluated step kept.
class Residuals final : public tcal::NormalEquationProblem {
 public:
  using Fn = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J)>;
  Residuals(Eigen::VectorXd x0, Fn fn) : x(std::move(x0)), fn_(std::move(fn)) {}
  NormalEquations at(const Eigen::VectorXd& at_x) const {
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    fn_(at_x, r, J);
    return {J.transpose() * J, J.transpose() * r, 0.5 * r.squaredNorm()};
  }
  NormalEquations evaluate(const Eigen::VectorXd& delta) override {
    evaluated.push_back(delta);
    return at(x + delta);
  }
  void step(const Eigen::VectorXd& delta) override {
    x += delta;
    ++steps;
  }
  Eigen::VectorXd x;
  std::vector<Eigen::VectorXd> evaluated;
  int steps = 0;

 private:
  Fn fn_;
};

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(v.size()));
  int k = 0;
  for (double d : v) x[k++] = d;
  return x;
}

// Rosenbrock's valley as least squares: r = (10 (x₂ − x₁²), 1 − x₁),
// minimum 0 at (1, 1).
void rosenbrock(const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
  r = vec({10 * (x[1] - x[0] * x[0]), 1 - x[0]});
  J.resize(2, 2);
  J << -20 * x[0], 10, -1, 0;
}

}  // namespace

TEST(LevenbergMarquardt, ReachesRosenbrocksMinimumFromTheClassicalStart) {
  Residuals p(vec({-1.2, 1.0}), rosenbrock);
  NormalEquations ne = p.at(p.x);
  const tcal::SolverStatus s = minimize(p, ne);
  EXPECT_EQ(s.termination, Termination::convergence) << s.message;
  EXPECT_TRUE(s.converged());
  EXPECT_NEAR(p.x[0], 1.0, 1e-10);
  EXPECT_NEAR(p.x[1], 1.0, 1e-10);
  // On exit `ne` is the equations at the end point (the covariance's H).
  const NormalEquations end = p.at(p.x);
  EXPECT_NEAR((ne.H - end.H).norm(), 0.0, 1e-6);
  EXPECT_GT(s.iterations, 5);  // a curved valley, not one Gauss–Newton step
  EXPECT_LT(s.iterations, 100);
}

TEST(LevenbergMarquardt, SolvesALinearProblemToItsNormalEquations) {
  // r = A x − b, 5 × 3, solution (AᵀA)⁻¹Aᵀb; LM at μ₀ = 1e-4 gets there in
  // a few damped steps.
  Eigen::MatrixXd A(5, 3);
  A << 1, 2, 0.5, -1, 0.3, 2, 0.2, -1, 1, 3, 1, -2, 0.5, 0.5, 0.5;
  const Eigen::VectorXd b = vec({1, -2, 0.5, 3, 0.1});
  Residuals p(vec({10, -10, 10}),
              [&](const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
                r = A * x - b;
                J = A;
              });
  NormalEquations ne = p.at(p.x);
  const tcal::SolverStatus s = minimize(p, ne);
  ASSERT_TRUE(s.converged()) << s.message;
  const Eigen::VectorXd truth = (A.transpose() * A).ldlt().solve(A.transpose() * b);
  EXPECT_LT((p.x - truth).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(LevenbergMarquardt, DampsHarderAfterARejectedStep) {
  // r(x) = atan x from x₀ = 3 with μ₀ = 1: J = 1/10, so the first step is
  // δ₁ = −r/(J (1 + μ₀)) = −atan(3)/0.2, landing where |atan| is larger
  // (rejected); μ doubles and δ₂ = −r/(J (1 + 2μ₀)) = −atan(3)/0.3 is
  // accepted. The solve then goes on to the root.
  SolverOptions o;
  o.initial_damping = 1.0;
  Residuals p(vec({3.0}), [](const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r = vec({std::atan(x[0])});
    J = Eigen::MatrixXd::Constant(1, 1, 1.0 / (1.0 + x[0] * x[0]));
  });
  NormalEquations ne = p.at(p.x);
  const tcal::SolverStatus s = minimize(p, ne, o);
  ASSERT_GE(p.evaluated.size(), 3u);
  EXPECT_NEAR(p.evaluated[0][0], -std::atan(3.0) / 0.2, 1e-12);
  EXPECT_GT(std::abs(std::atan(3.0 + p.evaluated[0][0])), std::atan(3.0));  // it was rejected
  EXPECT_NEAR(p.evaluated[1][0], -std::atan(3.0) / 0.3, 1e-12);
  EXPECT_TRUE(s.converged()) << s.message;
  EXPECT_NEAR(p.x[0], 0.0, 1e-9);
}

TEST(LevenbergMarquardt, NielsensUpdateOfTheDamping) {
  SolverOptions o;
  o.initial_damping = 1.0;
  tcal::LevenbergMarquardtStrategy lm(o);
  EXPECT_TRUE(lm.rejected());  // μ ν, ν = 2
  EXPECT_DOUBLE_EQ(lm.damping(), 2.0);
  EXPECT_TRUE(lm.rejected());  // ν doubled to 4
  EXPECT_DOUBLE_EQ(lm.damping(), 8.0);
  lm.accepted(1.0);  // a perfect model: max(1/3, 1 − 1) = 1/3
  EXPECT_DOUBLE_EQ(lm.damping(), 8.0 / 3.0);
  lm.accepted(0.5);  // 1 − 0³ = 1: unchanged
  EXPECT_DOUBLE_EQ(lm.damping(), 8.0 / 3.0);
  lm.accepted(0.25);  // 1 − (−0.5)³ = 1.125
  EXPECT_DOUBLE_EQ(lm.damping(), 8.0 / 3.0 * 1.125);
  EXPECT_TRUE(lm.rejected());  // ν was reset to 2 by the accepted steps
  EXPECT_DOUBLE_EQ(lm.damping(), 8.0 / 3.0 * 1.125 * 2.0);
  for (int k = 0; k < 200; ++k) lm.accepted(1.0);
  EXPECT_DOUBLE_EQ(lm.damping(), o.min_damping);
  o.max_damping = 4.0;
  tcal::LevenbergMarquardtStrategy capped(o);
  EXPECT_TRUE(capped.rejected());   // 2
  EXPECT_FALSE(capped.rejected());  // 8 > 4: no damped step will do
}

TEST(LevenbergMarquardt, TheStepIsTheDampedNormalEquationsSolution) {
  SolverOptions o;
  o.initial_damping = 0.5;
  const tcal::LevenbergMarquardtStrategy lm(o);
  NormalEquations ne;
  ne.H.resize(2, 2);
  ne.H << 4, 1, 1, 2;
  ne.g = vec({1, -1});
  Eigen::Matrix2d A = ne.H;
  A(0, 0) *= 1.5;
  A(1, 1) *= 1.5;
  const Eigen::Vector2d truth = A.inverse() * -ne.g;
  EXPECT_LT((lm.step(ne) - truth).norm(), 1e-15);
  // A diagonal element below the floor is damped at the floor.
  ne.H << 1, 0, 0, 1e-9;
  ne.g = vec({0, 1});
  EXPECT_NEAR(lm.step(ne)[1], -1.0 / (1e-9 + 0.5 * 1e-6), 1e-3);
}

TEST(LevenbergMarquardt, RankDeficiencyLeavesTheUnseenDirectionAlone) {
  // r = x₁ + x₂ − 1: the data fix only the sum. From (0, 0) every gradient
  // is along (1, 1), so the damped steps stay on the diagonal and end at
  // the minimum-norm solution (½, ½).
  Residuals p(vec({0, 0}), [](const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r = vec({x[0] + x[1] - 1});
    J = Eigen::MatrixXd::Ones(1, 2);
  });
  NormalEquations ne = p.at(p.x);
  const tcal::SolverStatus s = minimize(p, ne);
  EXPECT_TRUE(s.converged()) << s.message;
  EXPECT_NEAR(p.x[0], 0.5, 1e-10);
  EXPECT_NEAR(p.x[1], 0.5, 1e-10);
  // A parameter the residuals do not see at all is not moved.
  Residuals q(vec({0, 7}), [](const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r = vec({x[0] - 2});
    J = Eigen::MatrixXd::Zero(1, 2);
    J(0, 0) = 1;
  });
  ne = q.at(q.x);
  EXPECT_TRUE(minimize(q, ne).converged());
  EXPECT_NEAR(q.x[0], 2.0, 1e-10);
  EXPECT_EQ(q.x[1], 7.0);
}

TEST(LevenbergMarquardt, NonFiniteEquationsAreAFailureNotAResult) {
  Residuals p(vec({1.0}), [](const Eigen::VectorXd&, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r = vec({1.0});
    J = Eigen::MatrixXd::Constant(1, 1, std::numeric_limits<double>::quiet_NaN());
  });
  NormalEquations ne = p.at(p.x);
  const tcal::SolverStatus s = minimize(p, ne);
  EXPECT_EQ(s.termination, Termination::failure);
  EXPECT_FALSE(s.converged());
  EXPECT_EQ(s.message, "normal equations not finite");
  EXPECT_EQ(p.steps, 0);
  EXPECT_EQ(p.x[0], 1.0);
}

TEST(LevenbergMarquardt, RunsOutOfIterationsAsNoConvergence) {
  SolverOptions o;
  o.max_iterations = 2;
  Residuals p(vec({-1.2, 1.0}), rosenbrock);
  NormalEquations ne = p.at(p.x);
  const tcal::SolverStatus s = minimize(p, ne, o);
  EXPECT_EQ(s.termination, Termination::no_convergence);
  EXPECT_EQ(s.iterations, 2);
  EXPECT_EQ(s.message, "no convergence in 2 iterations");
  EXPECT_EQ(tcal::termination_name(s.termination), "no_convergence");
}

TEST(LevenbergMarquardt, AStepAtTheMinimumIsTakenWithoutAPass) {
  // A linear problem started 1e-12 from its solution: Gauss–Newton's step
  // is the whole way, below small_step, taken without evaluating it.
  Residuals p(vec({2.0 + 1e-12}),
              [](const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
                r = vec({x[0] - 2.0});
                J = Eigen::MatrixXd::Ones(1, 1);
              });
  NormalEquations ne = p.at(p.x);
  const tcal::SolverStatus s = minimize(p, ne);
  EXPECT_TRUE(s.converged());
  EXPECT_EQ(s.message, "step below 1e-11 (at the minimum)");
  EXPECT_TRUE(p.evaluated.empty());
  EXPECT_EQ(p.steps, 1);
  EXPECT_NEAR(p.x[0], 2.0, 1e-15);
  // An exact zero: nothing to do.
  Residuals z(vec({2.0}), [](const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r = vec({x[0] - 2.0});
    J = Eigen::MatrixXd::Ones(1, 1);
  });
  ne = z.at(z.x);
  EXPECT_EQ(minimize(z, ne).message, "zero cost or gradient");
  EXPECT_EQ(z.steps, 0);
}

TEST(LevenbergMarquardt, OptionsAreValidatedFieldByField) {
  std::string why;
  EXPECT_TRUE(SolverOptions{}.IsValid(&why));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<std::function<void(SolverOptions&)>, std::string>> bad = {
      {[](SolverOptions& o) { o.max_iterations = 0; }, "max_iterations"},
      {[](SolverOptions& o) { o.min_damping = 0; }, "min_damping"},
      {[&](SolverOptions& o) { o.initial_damping = nan; }, "initial_damping"},
      {[](SolverOptions& o) { o.initial_damping = 1e-13; }, "initial_damping"},
      {[](SolverOptions& o) { o.max_damping = 1e-5; }, "max_damping"},
      {[](SolverOptions& o) { o.max_damping = HUGE_VAL; }, "max_damping"},
      {[](SolverOptions& o) { o.diagonal_floor = 0; }, "diagonal_floor"},
      {[](SolverOptions& o) { o.diagonal_floor = 2; }, "diagonal_floor"},
      {[](SolverOptions& o) { o.step_tolerance = -1; }, "step_tolerance"},
      {[](SolverOptions& o) { o.small_step = 1e-15; }, "small_step"},
      {[&](SolverOptions& o) { o.small_step_damping = nan; }, "small_step_damping"},
      {[](SolverOptions& o) { o.cost_tolerance = 1; }, "cost_tolerance"},
  };
  for (const auto& [spoil, field] : bad) {
    SolverOptions o;
    spoil(o);
    why.clear();
    EXPECT_FALSE(o.IsValid(&why)) << field;
    EXPECT_EQ(why.rfind(field, 0), 0u) << why;
    Residuals p(vec({-1.2, 1.0}), rosenbrock);
    NormalEquations ne = p.at(p.x);
    EXPECT_THROW(minimize(p, ne, o), tcal::InputError) << field;
  }
}
