// Vogel-type fragments B_ij = (x_i/x_{j+1})^q (src/pbm/README.md).
#include <cmath>
#include <limits>
#include <stdexcept>

#include "src/pbm/component_tables.h"

namespace millpbm {

const BreakageModel& vogel_breakage_model() {
  static const BreakageModel model{
      "vogel",
      "B_ij = (x_i/x_{j+1})^q",
      {declare_parameter("q", "q", "1", 1.0, ParameterDomain::kPositive, std::numeric_limits<double>::quiet_NaN(), 1.0,
                         0.05, 10.0, false, "q: B_ij = (x_i/x_{j+1})^q (Vogel-type fragments)")},
      CaseForm::kParameters,
      [](const SizeGrid& grid, std::span<const double> values) {
        if (values.size() != 1) throw std::invalid_argument("wrong number of breakage parameters");
        return BreakageDistribution::vogel(grid, values[0]);
      },
      [](const SizeGrid& grid, std::span<const double> values, std::size_t i, std::size_t j, std::span<double> out) {
        const double rho = grid.upper_m(i) / grid.upper_m(j + 1);
        out[0] = std::pow(rho, values[0]) * std::log(rho);
      }};
  return model;
}

}  // namespace millpbm
