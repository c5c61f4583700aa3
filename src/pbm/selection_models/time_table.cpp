// k_i piecewise linear in time (times_min and a row of rate_per_min per time).
#include "src/pbm/component_tables.h"

namespace millpbm {

const SelectionModel& time_table_selection_model() {
  static const SelectionModel model{"time-table", "k_i(t) piecewise linear between rows of rates at times_min", {},
                                    CaseForm::kTimeTable, nullptr};
  return model;
}

}  // namespace millpbm
