// A free-b fit's nonparametric, normalisable B: the cumulative B_i1, i = 3..n, each a parameter.
#include <limits>
#include <stdexcept>
#include <string>

#include "src/pbm/component_tables.h"

namespace millpbm {

const BreakageModel& free_breakage_model() {
  // Started from the Austin B with the default Φ, γ, β (the fit may replace it by the Austin–Luckie
  // BII estimate); ln-scaled so that B stays positive.
  static const BreakageModel model{
      "free",
      "b_ij = B(i − j) − B(i − j + 1) from the cumulative B_i1 (a free-b fit's normalisable B)",
      {declare_parameter("B_<i>_1", "", "1", 1.0, ParameterDomain::kPositive, std::numeric_limits<double>::quiet_NaN(),
                         0.0, 1e-12, 1.0, true,
                         "the cumulative B_i1, i = 3..n (B_21 = 1), of a free-b fit's nonparametric, normalisable B")},
      CaseForm::kFitOnly,
      [](const SizeGrid& grid, std::span<const double> v) {
        const std::size_t n = grid.size();
        if (v.size() + 2 != n) throw std::invalid_argument("wrong number of breakage parameters");
        // b_ij = B(d) − B(d + 1) with d = i − j, B(1) = 1, B(d) = B_(d+1),1, the pan b_nj = B(n − j).
        auto cum = [&](std::size_t d) { return d == 1 ? 1.0 : (d < n ? v[d - 2] : 0.0); };
        for (std::size_t d = 1; d + 1 < n; ++d)
          if (cum(d + 1) > cum(d))
            throw std::invalid_argument("B_" + std::to_string(d + 2) + "_1 > B_" + std::to_string(d + 1) +
                                        "_1: B must not increase");
        std::vector<std::vector<double>> b(n, std::vector<double>(n, 0.0));
        for (std::size_t j = 0; j + 1 < n; ++j)
          for (std::size_t i = j + 1; i < n; ++i) b[i][j] = i + 1 < n ? cum(i - j) - cum(i - j + 1) : cum(i - j);
        return BreakageDistribution::tabulated(grid, b);
      },
      [](const SizeGrid&, std::span<const double>, std::size_t i, std::size_t j, std::span<double> out) {
        // B_ij = B(i − j) (B(1) = 1 fixed): only B_(i−j+1),1 moves it.
        const std::size_t d = i - j;
        if (d >= 2) out[d - 2] = 1.0;
      }};
  return model;
}

}  // namespace millpbm
