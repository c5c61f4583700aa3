// Austin's cumulative breakage function (docs/science.md §4), its value and derivatives in
// src/pbm/breakage_function.h.
#include <limits>
#include <stdexcept>

#include "src/pbm/component_tables.h"

namespace millpbm {

const BreakageModel& austin_breakage_model() {
  static const BreakageModel model = [] {
    using D = ParameterDomain;
    constexpr double kRequired = std::numeric_limits<double>::quiet_NaN();
    // γ and β are kept apart (γ ≤ 2.5 ≤ β): B is unchanged by swapping (Φ, γ) with (1 − Φ, β), so
    // with overlapping ranges a fit can land on the mirror image, or stall against a bound on its
    // way there. docs/science.md §4's typical ranges (γ 0.5–1.5, β 2.5–5) sit on either side.
    std::vector<ParameterSpec> v{
        declare_parameter("phi", "phi", "1", 1.0, D::kAny, kRequired, 0.5, 0.0, 1.0, false,
                          "Φ: the share of the fine (γ) power in B at 1 mm"),
        declare_parameter("gamma", "gamma", "1", 1.0, D::kPositive, kRequired, 1.0, 0.05, 2.5, false,
                          "γ: the exponent of B at the fine end"),
        declare_parameter("beta", "beta", "1", 1.0, D::kPositive, kRequired, 4.0, 2.5, 12.0, false,
                          "β: the exponent of B's coarse part"),
        declare_parameter("delta", "delta", "1", 1.0, D::kAny, 0.0, 0.0, -1.0, 1.0, false,
                          "δ: Φ_j = Φ (x̄_j/1 mm)^−δ; 0 (fixed unless freed) is a normalisable B"),
    };
    v[3].fixed = true;
    return BreakageModel{
        "austin", "B_ij = Φ_j ρ^γ + (1 − Φ_j) ρ^β, Φ_j = Φ (x̄_j/1 mm)^−δ", std::move(v), CaseForm::kParameters,
        [](const SizeGrid& grid, std::span<const double> values) {
          if (values.size() != 4) throw std::invalid_argument("wrong number of breakage parameters");
          return BreakageDistribution::austin(grid, {values[0], values[1], values[2], values[3]});
        },
        [](const SizeGrid& grid, std::span<const double> values, std::size_t i, std::size_t j, std::span<double> out) {
          const double rho = grid.upper_m(i) / grid.upper_m(j + 1);
          const AustinCumulative c =
              austin_cumulative(rho, grid.representative_m(j), {values[0], values[1], values[2], values[3]});
          out[0] = c.d_phi;
          out[1] = c.d_gamma;
          out[2] = c.d_beta;
          out[3] = c.d_delta;
        }};
  }();
  return model;
}

}  // namespace millpbm
