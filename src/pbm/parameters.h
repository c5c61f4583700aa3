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

#include "src/common/parameter_spec.h"
#include "src/common/size_grid.h"
#include "src/pbm/breakage_function.h"
#include "src/pbm/component_tables.h"
#include "src/pbm/kinetics.h"
#include "src/pbm/selection.h"

namespace millpbm {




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
