// Forward parameter sensitivities of the batch grinding equation with CVODES (docs/science.md §9):
//   ds_p/dt = J(t, m) s_p + ∂f/∂θ_p,  s_p(0) = 0   (the feed does not depend on the parameters),
// integrated with the state as one augmented ODE whose Newton matrix, block lower triangular with
// I − γJ on the diagonal, is solved block by block in O(n) behind a matrix-embedded
// SUNLinearSolver. The vector is interleaved, y[i·(P + 1)] = m_i, y[i·(P + 1) + p] = s_p,i, so that
// one pass over the classes serves every vector; the model side (the right-hand side and the
// Newton solve of all vectors at once) comes from ParametrisedModel's SensitivityKernel.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "src/pbm/batch_grinding.h"

namespace millpbm::estimation {

struct SensitivityOptions {
  // Local error tolerances. With sensitivity_error_control the sensitivities are error-controlled
  // with the same ones, so that an exact Jacobian is exact to the integration accuracy. When false
  // (and kinetics are first order) the local error test and the Newton convergence test see the
  // state alone and the sensitivities follow the state's steps (like CVodeSetSensErrCon(false)):
  // the system is linear and its Newton matrix exact, so the sensitivities converge with the state;
  // their accuracy is then that of the state's steps. The fit uses this; the checks against central
  // differences use both.
  bool sensitivity_error_control = true;
  double relative_tolerance = 1e-9;
  double absolute_tolerance = 1e-13;
};

// The model side of the augmented system, every vector in one call (interleaved like y).
struct SensitivityTerms {
  // ydot = [f(m), J s_p + ∂f/∂θ_p].
  std::function<void(const double* y, double* ydot)> augmented_rhs;
  // Solves the block lower-triangular Newton system [M 0; −γ A_p M] x = b, M = I − γJ(m_lin), m_lin
  // the state of `prediction`.
  std::function<void(double gamma, const double* prediction, const double* b, double* x)> newton_solve;
};

struct SensitivityTrajectory {
  std::vector<std::vector<double>> mass_fraction;             // [time][class]
  std::vector<std::vector<std::vector<double>>> sensitivity;  // [time][parameter][class], ∂m_i/∂θ_p
  long steps = 0;
  long rhs_evaluations = 0;
};

// Integrates the model from `initial` at times_s[0] to each time (non-decreasing), with
// `parameters` sensitivities when parameters > 0 (`terms` must then be set; with 0 the state alone
// is integrated and `terms` is not used). Throws std::runtime_error with CVODES' message when the
// integration fails.
SensitivityTrajectory solve_with_sensitivities(const BatchGrindingModel& model, std::span<const double> initial,
                                               std::span<const double> times_s, std::size_t parameters,
                                               const SensitivityTerms& terms, const SensitivityOptions& options = {});

}  // namespace millpbm::estimation
