// Forward parameter sensitivities of the batch grinding equation with CVODES (SCIENCE.md §9):
//   ds_p/dt = J(t, m) s_p + ∂f/∂θ_p,  s_p(0) = 0   (the feed does not depend on the parameters),
// where J is applied matrix-free (ModelEvaluator::jacobian_times, or for every vector at once by
// the batched terms below) and the Newton systems of the state and of every sensitivity share the
// same matrix I − γJ, solved in O(n) behind a matrix-embedded SUNLinearSolver.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "src/batch_grinding.h"

namespace millpbm::estimation {

// How the sensitivity equations are integrated (both by CVODES BDF, both error-controlled):
//  augmented  one ODE [m, s_1..s_P] whose Newton matrix, block lower triangular with I − γJ on the
//             diagonal, is solved block by block in O(n) each; few long vectors, so SUNDIALS'
//             per-vector overhead does not dominate for small grids (the default);
//  cvodes     CVODES' sensitivity module (CVodeSensInit, staggered corrector) with the same O(n)
//             solve serving every sensitivity system.
enum class SensitivityMethod { augmented, cvodes };

struct SensitivityOptions {
  SensitivityMethod method = SensitivityMethod::augmented;
  // Local error tolerances; the sensitivities are error-controlled with the same ones (CVodeSetSensErrCon),
  // so that an exact Jacobian is exact to the integration accuracy, not just "a direction".
  // augmented only: when false (and kinetics are first order) the local error test and the Newton
  // convergence test see the state alone and the sensitivities follow the state's steps (like
  // CVodeSetSensErrCon(false)). The system is linear and its Newton matrix exact, so the
  // sensitivity blocks converge with the state; their accuracy is then that of the state's steps,
  // not separately controlled. The fit uses this; the checks against central differences use both.
  bool sensitivity_error_control = true;
  double relative_tolerance = 1e-9;
  double absolute_tolerance = 1e-13;
};

// ∂f/∂θ_p at (t, m), written into `out` (size n).
using ParameterDerivative =
    std::function<void(std::size_t p, double time_s, std::span<const double> m, std::span<double> out)>;

// Optional batched form (ParametrisedModel's SensitivityKernel; what the fit uses). The augmented
// vector is then interleaved, y[i·(P + 1)] = m_i, y[i·(P + 1) + p] = s_p,i, so that one pass over
// the classes serves every vector; each callback covers all of them. When set, the augmented method
// uses these instead of the model's operators and the per-parameter `derivative`.
struct BatchedSensitivityTerms {
  // ydot = [f(m), J s_p + ∂f/∂θ_p], interleaved like y.
  std::function<void(const double* y, double* ydot)> augmented_rhs;
  // Solves the block lower-triangular Newton system [M 0; −γ A_p M] x = b, M = I − γJ(m_lin), m_lin
  // the state of `prediction` (interleaved like b).
  std::function<void(double gamma, const double* prediction, const double* b, double* x)> newton_solve;
  explicit operator bool() const { return augmented_rhs && newton_solve; }
};

struct SensitivityTrajectory {
  std::vector<std::vector<double>> mass_fraction;             // [time][class]
  std::vector<std::vector<std::vector<double>>> sensitivity;  // [time][parameter][class], ∂m_i/∂θ_p
  long steps = 0;
  long rhs_evaluations = 0;
};

// Integrates the model from `initial` at times_s[0] to each time (non-decreasing), with
// `parameters` sensitivities when parameters > 0 (`derivative` may then not be empty). Throws
// std::runtime_error with CVODES' message when the integration fails.
SensitivityTrajectory solve_with_sensitivities(const BatchGrindingModel& model, std::span<const double> initial,
                                               std::span<const double> times_s, std::size_t parameters,
                                               const ParameterDerivative& derivative,
                                               const SensitivityOptions& options = {},
                                               const BatchedSensitivityTerms& batched = {});

}  // namespace millpbm::estimation
