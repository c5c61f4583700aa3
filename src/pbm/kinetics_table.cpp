#include "src/pbm/kinetics_table.h"

#include <algorithm>

namespace millpbm {

std::string KineticsModel::params_row() const {
  std::string row = "kinetics_" + name;
  std::replace(row.begin(), row.end(), '-', '_');
  return row;
}

const std::vector<KineticsModel>& kinetics_models() {
  static const std::vector<KineticsModel> table{
      first_order_kinetics(),
      cushioning_kinetics(),
      power_kinetics(),
      distributed_strength_kinetics(),
      two_population_kinetics(),
  };
  return table;
}

const KineticsModel* find_kinetics_model(std::string_view name) {
  for (const KineticsModel& m : kinetics_models())
    if (m.name == name) return &m;
  return nullptr;
}

std::vector<std::string> kinetics_model_names() {
  std::vector<std::string> names;
  for (const KineticsModel& m : kinetics_models()) names.push_back(m.name);
  return names;
}

std::string kinetics_model_list() {
  const std::vector<std::string> names = kinetics_model_names();
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return out;
}

}  // namespace millpbm
