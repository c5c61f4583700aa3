#include "src/pbm/component_tables.h"

#include "src/common/model_table.h"

namespace millpbm {
namespace {

// The models a case file can name (a free-b fit's B is not one).
template <class Model>
std::string list(const std::vector<Model>& table) {
  std::vector<std::string> names;
  for (const Model& m : table)
    if (m.case_form != CaseForm::kFitOnly) names.push_back(m.name);
  return as_sentence(names);
}

}  // namespace

const std::vector<SelectionModel>& selection_models() {
  static const std::vector<SelectionModel> table{
      austin_selection_model(),     power_law_selection_model(),     table_selection_model(),
      time_table_selection_model(), vogel_peukert_selection_model(),
  };
  return table;
}

const std::vector<BreakageModel>& breakage_models() {
  static const std::vector<BreakageModel> table{
      austin_breakage_model(),
      vogel_breakage_model(),
      free_breakage_model(),
      table_breakage_model(),
  };
  return table;
}

const SelectionModel* find_selection_model(std::string_view name) { return find_by_name(selection_models(), name); }
const BreakageModel* find_breakage_model(std::string_view name) { return find_by_name(breakage_models(), name); }
std::string selection_model_list() { return list(selection_models()); }
std::string breakage_model_list() { return list(breakage_models()); }

}  // namespace millpbm
