// Lookups over a table of model descriptors (src/pbm/kinetics_table.h, src/pbm/component_tables.h,
// src/pbm/solver.h, estimation/fit_models.h): each descriptor has a `name`; these find one and
// write the names as a sentence for messages and --help, so no table writes its names twice.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace millpbm {

template <class Model>
const Model* find_by_name(const std::vector<Model>& table, std::string_view name) {
  for (const Model& m : table)
    if (name == m.name) return &m;
  return nullptr;
}

template <class Model>
std::vector<std::string> names_of(const std::vector<Model>& table) {
  std::vector<std::string> names;
  for (const Model& m : table) names.emplace_back(m.name);
  return names;
}

// "a, b or c".
inline std::string as_sentence(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return out;
}

}  // namespace millpbm
