// One descriptor per model a fit can choose (issue 17): its name (--model, fit.h5, params.csv's
// model row), the registry's selection and breakage models it is made of (src/pbm/parameters.h),
// what it needs and allows, and its line of documentation. The parametrised model, the fit, the
// kinetics comparison and the command line read these fields instead of comparing names.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace millpbm::estimation {

struct FitModel {
  std::string name;
  std::string summary;
  std::string selection;  // the registry's selection model (austin, power-law, table, vogel-peukert)
  std::string breakage;   // the registry's breakage model (austin, free)
  // k_i come from a DEM spectrum and the two material constants (--spectra).
  bool needs_spectrum = false;
  // Every k_i is a parameter of its own (free-k): started from a power-law fit.
  bool rates_are_parameters = false;
  // A nonparametric, normalisable B (free-b): needs a geometric grid and first-order kinetics.
  bool free_breakage = false;
};

// The models, the default (austin) first.
const std::vector<FitModel>& fit_models();
// The model of that name, or null.
const FitModel* find_fit_model(std::string_view name);
std::vector<std::string> fit_model_names();
// "austin, power-law, free-k, vogel-peukert or free-b"
std::string fit_model_list();

}  // namespace millpbm::estimation
