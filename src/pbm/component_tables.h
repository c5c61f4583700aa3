// One descriptor per selection and per breakage model (issue 17), as src/pbm/kinetics_table.h is for
// the kinetics: the name a case file's [selection]/[breakage] model and the registry use, its
// parameters, how a case file gives it, how to build it from values (with its derivatives), and
// its line of documentation. Each model is one file of src/pbm/selection_models/ or
// src/pbm/breakage_models/ and one line of a table in component_tables.cpp; the case reader,
// the registry (src/pbm/parameters.h) and README.md's parameter table iterate over the tables.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "src/common/parameter_spec.h"
#include "src/common/size_grid.h"
#include "src/pbm/breakage_function.h"
#include "src/pbm/selection.h"

namespace millpbm {

// k_i and ∂k_i/∂θ_p of a selection model at `values` (file units, in selection_parameters' order):
// rate_per_s[i] in 1/s, d_rate_per_s[p][i] in 1/s per file unit of θ_p, the pan's 0.
struct SelectionWithDerivatives {
  std::shared_ptr<const SelectionFunction> selection;
  std::vector<double> rate_per_s;
  std::vector<std::vector<double>> d_rate_per_s;
};

// How a case file's table gives a model: its parameters one key each, an array of k_i, a table of
// k_i over time, or DEM spectra with the material constants (src/pbm/case_file.cpp reads each).
enum class CaseForm { kParameters, kRateArray, kTimeTable, kSpectra, kMatrix, kFitOnly };

struct SelectionModel {
  std::string name;
  std::string summary;
  std::vector<ParameterSpec> parameters;  // as declared: a family has <i> in its name
  CaseForm case_form = CaseForm::kParameters;
  // Closed-form k_i with derivatives; null where the rates need more than the values (a spectrum).
  // Throws std::invalid_argument for values that give no model, the message starting with the
  // parameter's symbol.
  SelectionWithDerivatives (*build)(const SizeGrid& grid, std::span<const double> values) = nullptr;
};

struct BreakageModel {
  std::string name;
  std::string summary;
  std::vector<ParameterSpec> parameters;
  CaseForm case_form = CaseForm::kParameters;
  // The breakage function at `values`; null for a tabulated b (read as a matrix).
  BreakageDistribution (*build)(const SizeGrid& grid, std::span<const double> values) = nullptr;
  // ∂B_ij/∂θ_p for one entry i > j, every parameter at once (`out`: one per parameter).
  void (*cumulative_derivative)(const SizeGrid& grid, std::span<const double> values, std::size_t i, std::size_t j,
                                std::span<double> out) = nullptr;
};

const std::vector<SelectionModel>& selection_models();
const std::vector<BreakageModel>& breakage_models();
const SelectionModel* find_selection_model(std::string_view name);
const BreakageModel* find_breakage_model(std::string_view name);
// "austin, power-law, table, time-table or vogel-peukert" (case-file models only: kFitOnly left out)
std::string selection_model_list();
std::string breakage_model_list();

// The descriptors, each defined in its own file.
const SelectionModel& austin_selection_model();
const SelectionModel& power_law_selection_model();
const SelectionModel& table_selection_model();
const SelectionModel& time_table_selection_model();
const SelectionModel& vogel_peukert_selection_model();
const BreakageModel& austin_breakage_model();
const BreakageModel& vogel_breakage_model();
const BreakageModel& free_breakage_model();
const BreakageModel& table_breakage_model();

}  // namespace millpbm
