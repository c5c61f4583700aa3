// Austin's selection function with its hump (docs/science.md §4): k_i = a (x̄_i/1 mm)^α / (1 + (x̄_i/μ)^Λ).
#include <limits>
#include <stdexcept>

#include "src/common/units.h"
#include "src/pbm/component_tables.h"

namespace millpbm {
namespace {

constexpr double kPerMinute = units::per_minute_to_per_s(1.0);
constexpr double kRequired = std::numeric_limits<double>::quiet_NaN();

// Austin (hump) or its power law, per file unit (1/min, µm) of each parameter.
SelectionWithDerivatives austin_or_power_law(const SizeGrid& grid, std::span<const double> v, bool hump) {
  const std::size_t n = grid.size();
  if (v.size() != (hump ? 4u : 2u)) throw std::invalid_argument("wrong number of selection parameters");
  SelectionWithDerivatives out;
  out.rate_per_s.assign(n, 0.0);
  const double a_per_min = v[0], alpha = v[1], mu_um = hump ? v[2] : 0.0, lambda = hump ? v[3] : 0.0;
  const AustinSelectionParams p{a_per_min * kPerMinute, alpha, units::um_to_m(mu_um), lambda};
  out.selection = hump ? make_austin_selection(grid, p) : make_power_law_selection(grid, p.a_per_s, alpha);
  out.selection->rates_per_s(0.0, out.rate_per_s);
  out.d_rate_per_s.assign(v.size(), std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const AustinRate k = austin_rate(grid.representative_m(i), p);
    out.d_rate_per_s[0][i] = k.d_a * kPerMinute;
    out.d_rate_per_s[1][i] = k.d_alpha;
    if (hump) {
      out.d_rate_per_s[2][i] = k.d_mu_m * units::kMetresPerMicrometre;
      out.d_rate_per_s[3][i] = k.d_lambda;
    }
  }
  return out;
}

}  // namespace

const SelectionModel& austin_selection_model() {
  static const SelectionModel model = [] {
    using D = ParameterDomain;
    // Default bounds are wide on purpose: they keep the Latin-hypercube starts and the optimiser in
    // the region where the model is defined, not where we expect the answer.
    std::vector<ParameterSpec> v{
        declare_parameter("a_per_min", "a_per_min", "1/min", kPerMinute, D::kNonNegative, kRequired, 1.0, 1e-4, 1e3,
                          true, "a: the rate k of a 1 mm particle without the hump (docs/science.md §4)"),
        declare_parameter("alpha", "alpha", "1", 1.0, D::kAny, kRequired, 1.0, 0.0, 3.0, false,
                          "α: the slope of ln k against ln x below the hump"),
        // Optional in a case file: without the hump (Λ = 0) μ plays no part.
        declare_parameter("mu_um", "mu_um", "um", units::kMetresPerMicrometre, D::kPositive, 0.0, 0.5, 1e-3, 1e3, true,
                          "μ: the size at which the hump halves k (start and bounds: multiples of the top size)"),
        // Fit bounds from 0.5, not 0: as Λ → 0⁺ the hump factor tends to ½ while Λ = 0 is the power
        // law (factor 1), so a fit reaching Λ = 0 jumped and halved the meaning of a; below 0.5 the
        // hump bends ln k by less than the data resolve. No hump is the model power-law.
        declare_parameter("lambda", "lambda", "1", 1.0, D::kNonNegative, 0.0, 2.0, 0.5, 10.0, false,
                          "Λ: how fast k falls above μ; in a case file 0 is the power law (no hump)"),
    };
    v[2].relative_to_top_size = true;
    return SelectionModel{"austin", "k_i = a (x/1 mm)^α / (1 + (x/μ)^Λ)", std::move(v), CaseForm::kParameters,
                          [](const SizeGrid& grid, std::span<const double> values) {
                            return austin_or_power_law(grid, values, true);
                          }};
  }();
  return model;
}

const SelectionModel& power_law_selection_model() {
  static const SelectionModel model{
      "power-law", "k_i = a (x/1 mm)^α (Austin without the hump)",
      {austin_selection_model().parameters[0], austin_selection_model().parameters[1]}, CaseForm::kParameters,
      [](const SizeGrid& grid, std::span<const double> values) { return austin_or_power_law(grid, values, false); }};
  return model;
}

}  // namespace millpbm
