// A parameter declared once (issue 8, "a parameter is declared once"; issue 17, "every reader
// through the registry"): its name, the key a file uses for it, its unit as written in files, the
// factor to SI, the values it may take, the fit's start and bounds, and one line of meaning. The
// declarations of each layer's models live with the models (src/particle for the material
// constants, src/pbm for the PBM's components); every reader of a file takes a value through
// read_parameter, so one parameter has one validation rule wherever it is read.
#pragma once

#include <limits>
#include <string>

#include "src/common/toml_reader.h"

namespace millpbm {

// The values a parameter may take; checked where a file is read, so that the message names the key.
enum class ParameterDomain { kAny, kNonNegative, kPositive };

struct ParameterSpec {
  // The name in params.csv and on the fit's command line (--fix, --start, --bound). An indexed
  // family is declared once with <i> in its name ("k_<i>_per_min") and expanded per grid.
  std::string name;
  // The key in the component's case-file table ([selection], [breakage], [kinetics]); an indexed
  // family is one array key (rate_per_min), or none (B_<i>_1 only come from a free-b fit).
  std::string case_key;
  std::string unit;    // as written in files: "1/min", "um", "1", "kg/(J m)", "J m/kg"
  double to_si = 1.0;  // SI value = file value × to_si (1/min → 1/s: 1/60; µm → m: 1e-6)
  ParameterDomain domain = ParameterDomain::kAny;
  // The value a case file may leave out (NaN: the key is required).
  double case_default = std::numeric_limits<double>::quiet_NaN();
  // The fit: default start and bounds in file units, whether it fits ln θ (keeps θ > 0), whether
  // it holds the parameter at its start unless freed (δ: a normalisable B by default).
  double start = 0.0, lower = 0.0, upper = 0.0;
  bool log_scale = false;
  bool fixed = false;
  // Start and bounds are multiples of the grid's top size x_1 in µm (μ must be compared with sizes
  // the grid has), not absolute values.
  bool relative_to_top_size = false;
  // A setting of the component rather than a fitted parameter (kinetics_reference_um).
  bool fitted = true;
  // Kinetics parameters: the value at which the kinetics is first order (c = 0, cv = 0), NaN where
  // none is. A candidate started there from the first-order optimum begins at that optimum's cost,
  // so a nested fit can never end above its parent (estimation/kinetics_comparison.cpp).
  double first_order_value = std::numeric_limits<double>::quiet_NaN();
  std::string meaning;  // one line, for the docs
};

// A declaration, field by field.
ParameterSpec declare_parameter(std::string name, std::string case_key, std::string unit, double to_si,
                                ParameterDomain domain, double case_default, double start, double lower, double upper,
                                bool log_scale, std::string meaning);

// The value of `spec` under its case key in `table` (file units), checked against its domain (the
// message names file, line and key); the case default where the key is absent and the declaration
// has one, else "missing key".
double read_parameter(TableReader& table, const ParameterSpec& spec);

}  // namespace millpbm
