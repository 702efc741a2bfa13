#pragma once
/// @file solver_status.hpp
/// How an estimation ended: carried by every calibration result (coarse,
/// fine) instead of a bare flag, so that a caller and the calibration file
/// can tell a converged solution from one the solver gave up on.

#include <string>

namespace tcal {

struct SolverStatus {
  bool converged = true;
  int iterations = 0;    ///< solver iterations, summed over the fit's rounds
  std::string message;   ///< the solver's own last word, or what was done instead
};

}  // namespace tcal
