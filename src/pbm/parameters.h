// Named parameters of the model components (issue 8, "a parameter is declared once"): every
// parameter of a selection function, a breakage function, the kinetics and the Vogel–Peukert rates
// is declared here with its name (the case-file key and the params.csv name), its unit as written
// in files, the factor to SI, the fit's default start and bounds, whether the fit works on ln θ,
// and one line of meaning. Each component also gives its values and ∂/∂θ at a set of parameter
// values, so that the case reader, `--params`, the fit and the docs all read one declaration.
// (As CADET addresses parameters by id: here by name.)
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "src/common/size_grid.h"
#include "src/pbm/breakage_function.h"
#include "src/pbm/kinetics.h"
#include "src/pbm/selection.h"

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

// A declaration, field by field (the model files of src/pbm/kinetics_models use it).
ParameterSpec declare_parameter(std::string name, std::string case_key, std::string unit, double to_si,
                                ParameterDomain domain, double case_default, double start, double lower, double upper,
                                bool log_scale, std::string meaning);

// The components and their models, as a case file and the fit name them.
//   selection: "austin", "power-law", "table" (k_<i>_per_min), "vogel-peukert" (form A)
//   breakage:  "austin", "vogel", "free" (B_<i>_1 of a free-b fit)
//   kinetics:  the table of src/pbm/kinetics_table.h (first order has no parameter)
// The declarations as written (families with <i>), for docs and messages; empty for an unknown model.
const std::vector<ParameterSpec>& selection_declarations(std::string_view model);
const std::vector<ParameterSpec>& breakage_declarations(std::string_view model);
const std::vector<ParameterSpec>& kinetics_declarations(std::string_view model);

// The parameters of a model on `grid`, in the order its values are passed below: families expanded
// (k_1_per_min .. k_{n−1}_per_min; B_3_1 .. B_n_1), top-size-relative starts and bounds made
// absolute. Throws std::invalid_argument for an unknown model.
std::vector<ParameterSpec> selection_parameters(std::string_view model, const SizeGrid& grid);
std::vector<ParameterSpec> breakage_parameters(std::string_view model, const SizeGrid& grid);
// Fitted parameters only (kinetics_c, kinetics_cv, kinetics_f and kinetics_r; none for first order);
// kinetics_declarations also lists the reference size.
std::vector<ParameterSpec> kinetics_parameters(std::string_view model);

// The index i (from 1) of `name` in the family `pattern` ("k_<i>_per_min"); nullopt if it is not
// of that family.
std::optional<std::size_t> family_index(std::string_view pattern, std::string_view name);

// k_i and ∂k_i/∂θ_p of a selection model at `values` (file units, in selection_parameters' order):
// rate_per_s[i] in 1/s, d_rate_per_s[p][i] in 1/s per file unit of θ_p, the pan's 0. Not for
// vogel-peukert, whose rates need a spectrum (src/rates/vogel_peukert_rates.h). Throws
// std::invalid_argument for values that give no valid model, the message starting with the
// parameter's symbol ("a must be ...").
struct SelectionWithDerivatives {
  std::shared_ptr<const SelectionFunction> selection;
  std::vector<double> rate_per_s;
  std::vector<std::vector<double>> d_rate_per_s;
};
SelectionWithDerivatives selection_with_derivatives(std::string_view model, const SizeGrid& grid,
                                                    std::span<const double> values);

// The breakage function of a model at `values` (file units, breakage_parameters' order). "free":
// the cumulative B_i1 of a normalisable B, i = 3..n (B_21 = 1), b_ij = B(i − j) − B(i − j + 1) with
// B(d) = B_(d+1),1 and the pan b_nj = B(n − j); an increasing B is refused (std::invalid_argument).
BreakageDistribution breakage_from_parameters(std::string_view model, const SizeGrid& grid,
                                              std::span<const double> values);
// ∂B_ij/∂θ_p of the cumulative breakage function for one entry (i > j), every parameter at once,
// written out from the closed form: O(1) an entry, the reference the O(n) running sums of the fit's
// sensitivity kernel are tested against. `out`: one per parameter.
void cumulative_breakage_derivative(std::string_view model, const SizeGrid& grid, std::span<const double> values,
                                    std::size_t i, std::size_t j, std::span<double> out);
// The Austin B's column weights Φ_j = Φ (x̄_j/1 mm)^−δ and their derivatives (the pan's 0).
struct AustinColumnWeights {
  std::vector<double> phi_j, dphi_j_dphi, dphi_j_ddelta;
};
AustinColumnWeights austin_column_weights(const SizeGrid& grid, double phi, double delta);

// κ(F; c) of a kinetics model ("cushioning", "power"); its value, ∂κ/∂F and ∂κ/∂c.
std::unique_ptr<EffectivenessFactor> make_effectiveness_factor(std::string_view model, double c);

// The parameter table of README.md ("Parameters"), generated from the declarations: a test checks
// that the README holds exactly this text, so that the docs cannot drift from the code.
std::string parameter_table_markdown();

}  // namespace millpbm
