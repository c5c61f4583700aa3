// Exact forward sensitivities of a model with sub-classes (a distributed strength, docs/science.md
// §3.1, and two-population kinetics, §3.2), where the state x holds M sub-classes per class and the
// right-hand side is linear,
//   dx_im/dt = (A x)_im = w_m Σ_{j<i} b_ij V_j − s_m k_i x_im,   V_j = k_j Σ_m' s_m' x_jm'.
// For every parameter θ_p (selection, breakage, cv; f, r) the sensitivity σ_p = ∂x/∂θ_p obeys
//   dσ_p/dt = A σ_p + (∂A/∂θ_p) x,   σ_p(0) = (∂w_m/∂θ_p) m_i(0)
// (the feed is shared over the sub-classes by w_m: σ_f(0) = {m(0), −m(0)}, σ_cv(0) = ∂w_m/∂cv m(0)),
// with
//   ∂A/∂θ_p x:  selection:  w_m (B − I)-birth of ∂k_j S_j − s_m ∂k_i x_im       (S_j = Σ_m s_m x_jm)
//               breakage:   w_m Σ_j (∂b_ij/∂θ) V_j
//               cv:         ∂w_m Σ_j b_ij V_j + w_m Σ_j b_ij k_j Σ_m' ∂s_m' x_jm' − ∂s_m k_i x_im
//                           (∂s_m/∂cv, ∂w_m/∂cv of the Gauss rule: src/pbm/kinetics.h)
//               f:          ∂w_m Σ_j b_ij V_j,  ∂w = {1, −1}
//               r:          w_m Σ_j b_ij k_j x_j2 − [m = 2] k_i x_i2.
// The augmented system is integrated by CVODES with its Newton system, block lower triangular
// [M 0; −γ A_p M], M = I − γA, solved block by block with the model's O(n) sub-class solve
// (ModelEvaluator::solve_newton): x_0 = M⁻¹ b_0, x_p = M⁻¹ (b_p + γ A_p x_0), exact because A does
// not depend on the state. These derivatives are exact to the integration's accuracy (not finite
// differences); tests/estimation/two_population_test.cpp holds them against central
// differences at tight tolerance, for both forms.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "estimation/parametrised_model.h"
#include "estimation/sensitivities.h"

namespace millpbm::estimation {

class SubClassSensitivityKernel {
 public:
  // `parameters`: indices into the model's parameters; `scale`: the chain-rule factor of each (its
  // value for a log-scaled one). Throws std::invalid_argument unless the model has sub-classes.
  SubClassSensitivityKernel(const ModelInstance& instance, std::vector<std::size_t> parameters,
                            std::vector<double> scale);

  std::size_t parameters() const { return parameters_.size(); }
  std::size_t state_size() const { return states_; }  // N = classes × sub-classes
  // [x(0), σ_1(0), ..., σ_P(0)], block after block (N entries each), from the class masses m(0).
  std::vector<double> initial(std::span<const double> class_mass) const;
  // ydot = [A x, A σ_p + scale_p (∂A/∂θ_p) x], blocks like y.
  void augmented_rhs(double time_s, const double* y, double* ydot);
  // The block lower-triangular Newton system; x may alias b.
  void newton_solve(double time_s, double gamma, const double* b, double* x);
  // out = scale_q (∂A/∂θ_{parameters[q]}) x for a state x (N entries).
  void apply_parameter_derivative(std::size_t q, const double* x, double* out);

 private:
  // S_j = Σ_m s_m x_jm, V_j = k_j S_j and Σ_j b_ij V_j of x, shared by every parameter's term.
  void prepare(const double* x);
  // apply_parameter_derivative after prepare(x).
  void apply_prepared(std::size_t q, const double* x, double* out);

  const ModelInstance& instance_;
  ModelEvaluator evaluator_;
  std::vector<std::size_t> parameters_;
  std::vector<double> scale_;
  std::size_t n_ = 0, per_ = 0, states_ = 0;
  std::vector<double> x0_, coupling_, v_, birth_, scratch_;
  std::vector<double> strength_sum_, loss_, loss_birth_;  // prepare(x): S_j, V_j, Σ_j b_ij V_j
  // newton_solve: 1 + γ s_m k_i and its inverse per state; γ k_i, 1/D_i, D_i, C_i/D_i, Z_i per class.
  std::vector<double> denominator_, inverse_, step_, inverse_d_, sum_d_, scaled_c_, z_;
};

// The class masses at each of times_s (from times_s[0]) and ∂m_i/∂θ_p = Σ_m σ_p,im for the given
// parameters (none: the state alone). With options.sensitivity_error_control false only the state
// steers the steps (the sensitivities converge with it: the system is linear and its Newton
// matrix exact). Throws std::runtime_error with CVODES' message when the integration fails.
SensitivityTrajectory solve_subclass_sensitivities(const ModelInstance& instance,
                                                   std::span<const std::size_t> parameters,
                                                   std::span<const double> scale, std::span<const double> initial,
                                                   std::span<const double> times_s,
                                                   const SensitivityOptions& options = {});

}  // namespace millpbm::estimation
