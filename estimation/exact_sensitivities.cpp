#include "estimation/exact_sensitivities.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "src/pbm/solver.h"

namespace millpbm::estimation {
namespace {

// ∫_0^t e^{−k_j (t−τ)} e^{−k_l τ} dτ without cancellation for close rates.
double exponential_integral(double k_j, double k_l, double t) {
  const double gap = std::abs(k_j - k_l);
  const double slow = std::exp(-std::min(k_j, k_l) * t);
  if (gap == 0.0) return t * slow;
  return slow * (-std::expm1(-gap * t)) / gap;
}

// The rounding bound max|V|·max|V⁻¹|·n·ε above which the caller integrates instead. The bound is
// pessimistic: over 40 random Austin models (tests/estimation/exact_sensitivities_test.cpp) the
// closed form agreed with CVODES at rtol 1e-12 to 3e-9 of each sensitivity's scale wherever the
// bound stayed below 1e-7, and to 1.2e-8 at a bound of 1.2e-6; the fit's own CVODES sensitivities
// are good to ~1e-6.
constexpr double kGrowthLimit = 1e-7;

}  // namespace

std::optional<SensitivityTrajectory> exact_sensitivities(const ModelInstance& instance,
                                                         std::span<const std::size_t> parameters,
                                                         std::span<const double> scale,
                                                         std::span<const double> initial,
                                                         std::span<const double> times_s) {
  const BatchGrindingModel& model = *instance.model;
  if (!model.linear_time_invariant() || model.kinetics().distributed_strength()) return std::nullopt;
  const std::size_t n = model.size(), np = parameters.size();
  if (n == 0 || n > kExactSensitivityMaxClasses || initial.size() != n || scale.size() != np) return std::nullopt;
  const std::span<const double> k = instance.rate_per_s;
  if (k.size() != n || !breaking_rates_distinct(k)) return std::nullopt;

  // Eigenvectors, column by column (column-major, V[j·n + i] = V_ij): V_jj = 1 and
  // V_ij (k_i − k_j) = Σ_{j<=l<i} b_il k_l V_lj, one structured forward substitution each; e_j where
  // k_j = 0.
  std::vector<double> V(n * n, 0.0), d(n), zero(n, 0.0), y(n);
  for (std::size_t j = 0; j < n; ++j) {
    std::fill(y.begin(), y.end(), 0.0);
    y[j] = 1.0;
    if (k[j] == 0.0) {
      V[j * n + j] = 1.0;
      continue;
    }
    for (std::size_t i = 0; i < n; ++i) d[i] = k[i] - k[j];
    if (j + 1 < n) model.breakage().solve_lower_from(j + 1, k, d, zero, y);
    std::copy(y.begin() + static_cast<std::ptrdiff_t>(j), y.end(), V.begin() + static_cast<std::ptrdiff_t>(j * n + j));
  }
  // W = V⁻¹, unit lower triangular too: for the growth test and for V⁻¹ A_p V.
  std::vector<double> W(n * n, 0.0);
  for (std::size_t l = 0; l < n; ++l) {
    double* w = &W[l * n];
    w[l] = 1.0;
    for (std::size_t m = l; m < n; ++m)
      for (std::size_t i = m + 1; i < n; ++i) w[i] -= V[m * n + i] * w[m];
  }
  double largest_v = 0.0, largest_w = 0.0;
  for (std::size_t e = 0; e < n * n; ++e) {
    largest_v = std::max(largest_v, std::abs(V[e]));
    largest_w = std::max(largest_w, std::abs(W[e]));
  }
  constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
  if (!std::isfinite(largest_v) || !std::isfinite(largest_w) ||
      largest_v * largest_w * static_cast<double>(n) * kEpsilon > kGrowthLimit)
    return std::nullopt;

  // c = V⁻¹ m(0).
  std::vector<double> c(n, 0.0);
  for (std::size_t m = 0; m < n; ++m)
    for (std::size_t i = m; i < n; ++i) c[i] += W[m * n + i] * initial[m];

  // G_p = V⁻¹ (scale_p A_p) V, lower triangular, column l from A_p applied to V's column l
  // (ParametrisedModel::rhs_parameter_derivative is A_p m for first-order kinetics).
  std::vector<std::vector<double>> G(np, std::vector<double>(n * n, 0.0));
  std::vector<double> column(n), applied(n), scratch(6 * n);
  for (std::size_t p = 0; p < np; ++p)
    for (std::size_t l = 0; l < n; ++l) {
      for (std::size_t i = 0; i < n; ++i) column[i] = V[l * n + i];
      ParametrisedModel::rhs_parameter_derivative(instance, parameters[p], column, applied, scratch);
      double* g = &G[p][l * n];
      for (std::size_t m = l; m < n; ++m) {
        const double a = scale[p] * applied[m];
        if (a == 0.0) continue;
        for (std::size_t j = m; j < n; ++j) g[j] += W[m * n + j] * a;
      }
    }

  SensitivityTrajectory out;
  out.mass_fraction.reserve(times_s.size());
  if (np > 0) out.sensitivity.reserve(times_s.size());
  const double t0 = times_s.empty() ? 0.0 : times_s[0];
  std::vector<double> phi(n * n, 0.0), u(n);
  for (const double time_s : times_s) {
    const double t = time_s - t0;
    std::vector<double> m(n, 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      const double weight = std::exp(-k[j] * t) * c[j];
      for (std::size_t i = j; i < n; ++i) m[i] += V[j * n + i] * weight;
    }
    if (np > 0) {
      for (std::size_t l = 0; l < n; ++l)
        for (std::size_t j = l; j < n; ++j) phi[l * n + j] = exponential_integral(k[j], k[l], t) * c[l];
      std::vector<std::vector<double>> s(np, std::vector<double>(n, 0.0));
      for (std::size_t p = 0; p < np; ++p) {
        std::fill(u.begin(), u.end(), 0.0);
        const double* g = G[p].data();
        for (std::size_t l = 0; l < n; ++l)
          for (std::size_t j = l; j < n; ++j) u[j] += g[l * n + j] * phi[l * n + j];
        for (std::size_t j = 0; j < n; ++j) {
          if (u[j] == 0.0) continue;
          for (std::size_t i = j; i < n; ++i) s[p][i] += V[j * n + i] * u[j];
        }
        for (const double v : s[p])
          if (!std::isfinite(v)) return std::nullopt;
      }
      out.sensitivity.push_back(std::move(s));
    }
    for (const double v : m)
      if (!std::isfinite(v)) return std::nullopt;
    out.mass_fraction.push_back(std::move(m));
  }
  return out;
}

}  // namespace millpbm::estimation
