// A tabulated b_ij (the matrix b, row i receives from column j).
#include "src/pbm/component_tables.h"

namespace millpbm {

const BreakageModel& table_breakage_model() {
  static const BreakageModel model{"table", "b_ij given as a matrix b (row i receives from column j)", {},
                                   CaseForm::kMatrix, nullptr, nullptr};
  return model;
}

}  // namespace millpbm
