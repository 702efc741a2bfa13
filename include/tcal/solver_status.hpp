#pragma once
/// @file solver_status.hpp
/// How an estimation ended: carried by every calibration result (coarse,
/// fine) instead of a bare flag, so that a caller and the calibration file
/// can tell a converged solution from one the solver gave up on.
///
/// As Ceres' Solver::Summary: a termination type for programs, and the
/// solver's message, naming the criterion that stopped it, for people.

#include <string>
#include <string_view>

namespace tcal {

/// Why an estimation stopped (Ceres' TerminationType, without the user
/// callbacks tcal does not have).
enum class Termination {
  convergence,     ///< a convergence criterion was met: the result is the minimum
  no_convergence,  ///< the iteration budget ran out first
  failure,         ///< the solver could not go on (singular or non-finite equations)
};

/// `convergence`, `no_convergence`, `failure`: the calibration file's words.
std::string_view termination_name(Termination t);

struct SolverStatus {
  Termination termination = Termination::convergence;
  int iterations = 0;    ///< solver iterations, summed over the fit's rounds
  std::string message;   ///< the solver's own last word, or what was done instead
  /// Whether the result is a minimum (termination is `convergence`).
  bool converged() const { return termination == Termination::convergence; }
};

}  // namespace tcal
