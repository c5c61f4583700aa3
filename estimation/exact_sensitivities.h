// The state and its parameter sensitivities in closed form for a linear time-invariant model
// (first-order kinetics, constant rates), where dm/dt = A m with A = (B − I) diag(k) constant.
//
// A is lower triangular with the eigenvalues λ_j = −k_j on its diagonal; with distinct rates it is
// diagonalised by a unit lower-triangular V (Reid's solution, docs/science.md §3):
//   m(t) = V e^{Λt} c,  c = V⁻¹ m(0).
// The derivative of the matrix exponential along A_p = ∂A/∂θ_p (the Daleckii–Krein formula) gives
// the sensitivities exactly, with no integration:
//   s_p(t) = V [(V⁻¹ A_p V) ∘ Φ(t)] c,  Φ_jl(t) = ∫_0^t e^{λ_j (t−τ)} e^{λ_l τ} dτ,
// evaluated as e^{max(λ_j, λ_l) t}·(−expm1(−|λ_j − λ_l| t))/|λ_j − λ_l| (t e^{λ_j t} on the
// diagonal), which loses no digits when two rates are close. V⁻¹ A_p V is dense: O(P n³) per
// evaluation, so it pays for the fit's usual sizes, not for thousands of classes.
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include "estimation/parametrised_model.h"
#include "estimation/sensitivities.h"

namespace millpbm::estimation {

// Classes above which the closed form costs more than CVODES' O(n) steps (measured: bench/RESULTS.md).
inline constexpr std::size_t kExactSensitivityMaxClasses = 120;

// The state at each of times_s (from times_s[0]) and, for the given parameters (indices into the
// model's parameters, each scaled by its chain-rule factor `scale`, as SensitivityKernel takes
// them), ∂m/∂θ. Returns nothing where the closed form does not apply or cannot be trusted, and the
// caller integrates instead: kinetics not first order or rates not constant, more than
// kExactSensitivityMaxClasses classes, two breaking classes with equal rates (a repeated
// eigenvalue that may lack an eigenvector; classes with k = 0 may share it), or eigenvectors so
// ill-conditioned (the rounding bound max|V|·max|V⁻¹|·n·ε above 1e-7) that rounding could reach
// the integrators' accuracy.
std::optional<SensitivityTrajectory> exact_sensitivities(const ModelInstance& instance,
                                                         std::span<const std::size_t> parameters,
                                                         std::span<const double> scale,
                                                         std::span<const double> initial,
                                                         std::span<const double> times_s);

}  // namespace millpbm::estimation
