// A rate per breaking class (k_<i>_per_min; in a case file the array rate_per_min).
#include <limits>
#include <stdexcept>

#include "src/common/units.h"
#include "src/pbm/component_tables.h"

namespace millpbm {

const SelectionModel& table_selection_model() {
  static const SelectionModel model{
      "table",
      "k_i given per breaking class",
      {declare_parameter("k_<i>_per_min", "rate_per_min", "1/min", units::per_minute_to_per_s(1.0),
                         ParameterDomain::kNonNegative, std::numeric_limits<double>::quiet_NaN(), 0.1, 1e-8, 1e3, true,
                         "k_i of breaking class i (1 = the coarsest; the pan does not break)")},
      CaseForm::kRateArray,
      [](const SizeGrid& grid, std::span<const double> v) {
        const std::size_t n = grid.size();
        if (v.size() + 1 != n) throw std::invalid_argument("wrong number of selection parameters");
        SelectionWithDerivatives out;
        out.rate_per_s.assign(n, 0.0);
        out.d_rate_per_s.assign(v.size(), std::vector<double>(n, 0.0));
        for (std::size_t i = 0; i + 1 < n; ++i) {
          out.rate_per_s[i] = units::per_minute_to_per_s(v[i]);
          out.d_rate_per_s[i][i] = units::per_minute_to_per_s(1.0);
        }
        out.selection = make_table_selection(grid, out.rate_per_s);
        return out;
      }};
  return model;
}

}  // namespace millpbm
