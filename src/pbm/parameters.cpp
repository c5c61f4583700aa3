#include "src/pbm/parameters.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "src/common/units.h"
#include "src/pbm/kinetics_table.h"

namespace millpbm {
namespace {

constexpr double kPerMinute = units::per_minute_to_per_s(1.0);  // 1/min in 1/s
constexpr double kMicrometre = units::kMetresPerMicrometre;
constexpr double kRequired = std::numeric_limits<double>::quiet_NaN();

using D = ParameterDomain;

// Default bounds are wide on purpose: they keep the Latin-hypercube starts and the optimiser in the
// region where the model is defined (Φ in [0, 1], positive exponents), not where we expect the
// answer.
ParameterSpec spec(std::string name, std::string case_key, std::string unit, double to_si, D domain,
                   double case_default, double start, double lower, double upper, bool log_scale, std::string meaning) {
  return declare_parameter(std::move(name), std::move(case_key), std::move(unit), to_si, domain, case_default, start,
                           lower, upper, log_scale, std::move(meaning));
}

const std::vector<ParameterSpec>& austin_selection() {
  static const std::vector<ParameterSpec> specs = [] {
    std::vector<ParameterSpec> v{
        spec("a_per_min", "a_per_min", "1/min", kPerMinute, D::kNonNegative, kRequired, 1.0, 1e-4, 1e3, true,
             "a: the rate k of a 1 mm particle without the hump (docs/science.md §4)"),
        spec("alpha", "alpha", "1", 1.0, D::kAny, kRequired, 1.0, 0.0, 3.0, false,
             "α: the slope of ln k against ln x below the hump"),
        // Optional in a case file: without the hump (Λ = 0) μ plays no part.
        spec("mu_um", "mu_um", "um", kMicrometre, D::kPositive, 0.0, 0.5, 1e-3, 1e3, true,
             "μ: the size at which the hump halves k (start and bounds: multiples of the top size)"),
        // Fit bounds from 0.5, not 0: as Λ → 0⁺ the hump factor tends to ½ while Λ = 0 is the power
        // law (factor 1), so a fit reaching Λ = 0 jumped and halved the meaning of a; below 0.5 the
        // hump bends ln k by less than the data resolve. No hump is the model power-law.
        spec("lambda", "lambda", "1", 1.0, D::kNonNegative, 0.0, 2.0, 0.5, 10.0, false,
             "Λ: how fast k falls above μ; in a case file 0 is the power law (no hump)"),
    };
    v[2].relative_to_top_size = true;
    return v;
  }();
  return specs;
}

const std::vector<ParameterSpec>& power_law_selection() {
  static const std::vector<ParameterSpec> specs{austin_selection()[0], austin_selection()[1]};
  return specs;
}

const std::vector<ParameterSpec>& table_selection() {
  static const std::vector<ParameterSpec> specs{
      spec("k_<i>_per_min", "rate_per_min", "1/min", kPerMinute, D::kNonNegative, kRequired, 0.1, 1e-8, 1e3, true,
           "k_i of breaking class i (1 = the coarsest; the pan does not break)")};
  return specs;
}

const std::vector<ParameterSpec>& vogel_peukert_selection() {
  // Vogel & Peukert's material constants (docs/science.md §6), also the keys of a MATERIAL.toml.
  static const std::vector<ParameterSpec> specs{
      spec("f_mat_kg_per_J_m", "f_mat_kg_per_J_m", "kg/(J m)", 1.0, D::kPositive, kRequired, 1.0, 1e-4, 1e4, true,
           "f_Mat: the material's breakage propensity per unit size and specific energy"),
      spec("x_w_min_J_m_per_kg", "x_w_min_J_m_per_kg", "J m/kg", 1.0, D::kNonNegative, kRequired, 0.01, 1e-8, 10.0,
           true, "x·W_min: the threshold energy times size; W_min,i = x·W_min / x̄_i"),
  };
  return specs;
}

const std::vector<ParameterSpec>& austin_breakage() {
  static const std::vector<ParameterSpec> specs = [] {
    // γ and β are kept apart (γ ≤ 2.5 ≤ β): B is unchanged by swapping (Φ, γ) with (1 − Φ, β), so
    // with overlapping ranges a fit can land on the mirror image, or stall against a bound on its
    // way there. docs/science.md §4's typical ranges (γ 0.5–1.5, β 2.5–5) sit on either side.
    std::vector<ParameterSpec> v{
        spec("phi", "phi", "1", 1.0, D::kAny, kRequired, 0.5, 0.0, 1.0, false,
             "Φ: the share of the fine (γ) power in B at 1 mm"),
        spec("gamma", "gamma", "1", 1.0, D::kPositive, kRequired, 1.0, 0.05, 2.5, false,
             "γ: the exponent of B at the fine end"),
        spec("beta", "beta", "1", 1.0, D::kPositive, kRequired, 4.0, 2.5, 12.0, false,
             "β: the exponent of B's coarse part"),
        spec("delta", "delta", "1", 1.0, D::kAny, 0.0, 0.0, -1.0, 1.0, false,
             "δ: Φ_j = Φ (x̄_j/1 mm)^−δ; 0 (fixed unless freed) is a normalisable B"),
    };
    v[3].fixed = true;
    return v;
  }();
  return specs;
}

const std::vector<ParameterSpec>& vogel_breakage() {
  static const std::vector<ParameterSpec> specs{spec("q", "q", "1", 1.0, D::kPositive, kRequired, 1.0, 0.05, 10.0,
                                                     false, "q: B_ij = (x_i/x_{j+1})^q (Vogel-type fragments)")};
  return specs;
}

const std::vector<ParameterSpec>& free_breakage() {
  // Started from the Austin B with the default Φ, γ, β (the fit may replace it by the Austin–Luckie
  // BII estimate); ln-scaled so that B stays positive.
  static const std::vector<ParameterSpec> specs{
      spec("B_<i>_1", "", "1", 1.0, D::kPositive, kRequired, 0.0, 1e-12, 1.0, true,
           "the cumulative B_i1, i = 3..n (B_21 = 1), of a free-b fit's nonparametric, normalisable B")};
  return specs;
}

const std::vector<ParameterSpec> kNone;

std::string expand(const std::string& pattern, std::size_t i) {
  const std::size_t at = pattern.find("<i>");
  return pattern.substr(0, at) + std::to_string(i) + pattern.substr(at + 3);
}

std::vector<ParameterSpec> expanded(const std::vector<ParameterSpec>& declared, const SizeGrid& grid,
                                    std::string_view model, const char* component) {
  if (&declared == &kNone)
    throw std::invalid_argument("unknown " + std::string(component) + " model '" + std::string(model) + "'");
  const std::size_t n = grid.size();
  const double top_um = units::m_to_um(grid.upper_m(0));
  std::vector<ParameterSpec> out;
  for (const ParameterSpec& d : declared) {
    if (d.name.find("<i>") == std::string::npos) {
      ParameterSpec s = d;
      if (s.relative_to_top_size) {
        s.start *= top_um;
        s.lower *= top_um;
        s.upper *= top_um;
      }
      out.push_back(std::move(s));
      continue;
    }
    const bool cumulative = d.name.rfind("B_", 0) == 0;
    // k_i for the n − 1 breaking classes; B_i1 for i = 3..n.
    for (std::size_t i = cumulative ? 3 : 1; i <= (cumulative ? n : n - 1); ++i) {
      ParameterSpec s = d;
      s.name = expand(d.name, i);
      if (cumulative) {
        const double rho = grid.upper_m(i - 1) / grid.upper_m(1);
        s.start = 0.5 * rho + 0.5 * std::pow(rho, 4.0);  // the Austin B with Φ = 0.5, γ = 1, β = 4
      }
      out.push_back(std::move(s));
    }
  }
  return out;
}

}  // namespace

ParameterSpec declare_parameter(std::string name, std::string case_key, std::string unit, double to_si,
                                ParameterDomain domain, double case_default, double start, double lower, double upper,
                                bool log_scale, std::string meaning) {
  ParameterSpec s;
  s.name = std::move(name);
  s.case_key = std::move(case_key);
  s.unit = std::move(unit);
  s.to_si = to_si;
  s.domain = domain;
  s.case_default = case_default;
  s.start = start;
  s.lower = lower;
  s.upper = upper;
  s.log_scale = log_scale;
  s.meaning = std::move(meaning);
  return s;
}

const std::vector<ParameterSpec>& selection_declarations(std::string_view model) {
  if (model == "austin") return austin_selection();
  if (model == "power-law") return power_law_selection();
  if (model == "table") return table_selection();
  if (model == "vogel-peukert") return vogel_peukert_selection();
  return kNone;
}

const std::vector<ParameterSpec>& breakage_declarations(std::string_view model) {
  if (model == "austin") return austin_breakage();
  if (model == "vogel") return vogel_breakage();
  if (model == "free") return free_breakage();
  return kNone;
}

const std::vector<ParameterSpec>& kinetics_declarations(std::string_view model) {
  // First order is a model of the table without parameters; "unknown" is kNone, as for the others.
  const KineticsModel* m = find_kinetics_model(model);
  return m != nullptr && !m->parameters.empty() ? m->parameters : kNone;
}

std::vector<ParameterSpec> selection_parameters(std::string_view model, const SizeGrid& grid) {
  return expanded(selection_declarations(model), grid, model, "selection");
}

std::vector<ParameterSpec> breakage_parameters(std::string_view model, const SizeGrid& grid) {
  return expanded(breakage_declarations(model), grid, model, "breakage");
}

std::vector<ParameterSpec> kinetics_parameters(std::string_view model) {
  const KineticsModel* m = find_kinetics_model(model);
  if (m == nullptr) throw std::invalid_argument("unknown kinetics model '" + std::string(model) + "'");
  std::vector<ParameterSpec> out;
  for (const ParameterSpec& s : m->parameters)
    if (s.fitted) out.push_back(s);
  return out;
}

std::optional<std::size_t> family_index(std::string_view pattern, std::string_view name) {
  const std::size_t at = pattern.find("<i>");
  if (at == std::string_view::npos) return std::nullopt;
  const std::string_view prefix = pattern.substr(0, at), suffix = pattern.substr(at + 3);
  if (name.size() <= prefix.size() + suffix.size() || name.substr(0, prefix.size()) != prefix ||
      name.substr(name.size() - suffix.size()) != suffix)
    return std::nullopt;
  const std::string_view digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string_view::npos) return std::nullopt;
  return std::stoul(std::string(digits));
}

SelectionWithDerivatives selection_with_derivatives(std::string_view model, const SizeGrid& grid,
                                                    std::span<const double> v) {
  const std::size_t n = grid.size();
  SelectionWithDerivatives out;
  out.rate_per_s.assign(n, 0.0);
  if (model == "austin" || model == "power-law") {
    const bool hump = model == "austin";
    if (v.size() != (hump ? 4u : 2u)) throw std::invalid_argument("wrong number of selection parameters");
    const double a_per_min = v[0], alpha = v[1], mu_um = hump ? v[2] : 0.0, lambda = hump ? v[3] : 0.0;
    const AustinSelectionParams p{a_per_min * kPerMinute, alpha, mu_um * kMicrometre, lambda};
    out.selection = hump ? make_austin_selection(grid, p) : make_power_law_selection(grid, p.a_per_s, alpha);
    out.selection->rates_per_s(0.0, out.rate_per_s);
    out.d_rate_per_s.assign(v.size(), std::vector<double>(n, 0.0));
    // Per file unit (1/min, µm) of each parameter.
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const AustinRate k = austin_rate(grid.representative_m(i), p);
      out.d_rate_per_s[0][i] = k.d_a * kPerMinute;
      out.d_rate_per_s[1][i] = k.d_alpha;
      if (hump) {
        out.d_rate_per_s[2][i] = k.d_mu_m * kMicrometre;
        out.d_rate_per_s[3][i] = k.d_lambda;
      }
    }
    return out;
  }
  if (model == "table") {
    if (v.size() + 1 != n) throw std::invalid_argument("wrong number of selection parameters");
    out.d_rate_per_s.assign(v.size(), std::vector<double>(n, 0.0));
    for (std::size_t i = 0; i + 1 < n; ++i) {
      out.rate_per_s[i] = v[i] * kPerMinute;
      out.d_rate_per_s[i][i] = kPerMinute;
    }
    out.selection = make_table_selection(grid, out.rate_per_s);
    return out;
  }
  throw std::invalid_argument("no closed-form rates for selection model '" + std::string(model) + "'");
}

BreakageDistribution breakage_from_parameters(std::string_view model, const SizeGrid& grid, std::span<const double> v) {
  if (model == "austin") {
    if (v.size() != 4) throw std::invalid_argument("wrong number of breakage parameters");
    return BreakageDistribution::austin(grid, {v[0], v[1], v[2], v[3]});
  }
  if (model == "vogel") {
    if (v.size() != 1) throw std::invalid_argument("wrong number of breakage parameters");
    return BreakageDistribution::vogel(grid, v[0]);
  }
  if (model == "free") {
    const std::size_t n = grid.size();
    if (v.size() + 2 != n) throw std::invalid_argument("wrong number of breakage parameters");
    // b_ij = B(d) − B(d + 1) with d = i − j, B(1) = 1, B(d) = B_(d+1),1, the pan b_nj = B(n − j).
    auto cum = [&](std::size_t d) { return d == 1 ? 1.0 : (d < n ? v[d - 2] : 0.0); };
    for (std::size_t d = 1; d + 1 < n; ++d)
      if (cum(d + 1) > cum(d))
        throw std::invalid_argument("B_" + std::to_string(d + 2) + "_1 > B_" + std::to_string(d + 1) +
                                    "_1: B must not increase");
    std::vector<std::vector<double>> b(n, std::vector<double>(n, 0.0));
    for (std::size_t j = 0; j + 1 < n; ++j)
      for (std::size_t i = j + 1; i < n; ++i) b[i][j] = i + 1 < n ? cum(i - j) - cum(i - j + 1) : cum(i - j);
    return BreakageDistribution::tabulated(grid, b);
  }
  throw std::invalid_argument("unknown breakage model '" + std::string(model) + "'");
}

void cumulative_breakage_derivative(std::string_view model, const SizeGrid& grid, std::span<const double> v,
                                    std::size_t i, std::size_t j, std::span<double> out) {
  std::fill(out.begin(), out.end(), 0.0);
  if (i <= j) return;
  if (model == "free") {
    // B_ij = B(i − j) (B(1) = 1 fixed): only B_(i−j+1),1 moves it.
    const std::size_t d = i - j;
    if (d >= 2) out[d - 2] = 1.0;
    return;
  }
  const double rho = grid.upper_m(i) / grid.upper_m(j + 1), log_rho = std::log(rho);
  if (model == "vogel") {
    out[0] = std::pow(rho, v[0]) * log_rho;
    return;
  }
  // The Austin B (docs/science.md §4), its derivatives beside its value in src/pbm/breakage_function.h.
  const AustinCumulative c = austin_cumulative(rho, grid.representative_m(j), {v[0], v[1], v[2], v[3]});
  out[0] = c.d_phi;
  out[1] = c.d_gamma;
  out[2] = c.d_beta;
  out[3] = c.d_delta;
}

AustinColumnWeights austin_column_weights(const SizeGrid& grid, double phi, double delta) {
  const std::size_t n = grid.size();
  AustinColumnWeights w;
  w.phi_j.assign(n, 0.0);
  w.dphi_j_dphi.assign(n, 0.0);
  w.dphi_j_ddelta.assign(n, 0.0);
  for (std::size_t j = 0; j + 1 < n; ++j) {
    const AustinColumnWeight c = austin_column_weight(grid.representative_m(j), phi, delta);
    w.phi_j[j] = c.value;
    w.dphi_j_dphi[j] = c.d_phi;
    w.dphi_j_ddelta[j] = c.d_delta;
  }
  return w;
}

std::unique_ptr<EffectivenessFactor> make_effectiveness_factor(std::string_view model, double c) {
  const KineticsModel* m = find_kinetics_model(model);
  if (m != nullptr && m->factor != nullptr) return m->factor(c);
  throw std::invalid_argument("unknown kinetics model '" + std::string(model) + "'");
}

std::string parameter_table_markdown() {
  std::string out =
      "| component | model | name | case key | unit | fit start | fit bounds | fitted as | meaning |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  auto number = [](double v, bool relative) { return relative ? fmt::format("{:g}·x₁", v) : fmt::format("{:g}", v); };
  auto rows = [&](const char* component, const char* model, const std::vector<ParameterSpec>& specs) {
    for (const ParameterSpec& s : specs) {
      const bool family = s.name.find("<i>") != std::string::npos;
      const std::string key = s.case_key.empty() ? "(params.csv only)"
                              : family           ? "`" + s.case_key + "` (array)"
                                                 : "`" + s.case_key + "`";
      const std::string start = !s.fitted                              ? "-"
                                : family && s.name.rfind("B_", 0) == 0 ? "Austin B"
                                                                       : number(s.start, s.relative_to_top_size);
      const std::string bounds = s.fitted ? fmt::format("[{}, {}]", number(s.lower, s.relative_to_top_size),
                                                        number(s.upper, s.relative_to_top_size))
                                          : "-";
      const std::string as = !s.fitted ? "not fitted"
                             : s.fixed ? (s.log_scale ? "ln θ, fixed" : "θ, fixed")
                                       : (s.log_scale ? "ln θ" : "θ");
      out += fmt::format("| {} | {} | `{}` | {} | {} | {} | {} | {} | {} |\n", component, model, s.name, key, s.unit,
                         start, bounds, as, s.meaning);
    }
  };
  for (const char* m : {"austin", "power-law", "table", "vogel-peukert"})
    rows("selection", m, selection_declarations(m));
  for (const char* m : {"austin", "vogel", "free"}) rows("breakage", m, breakage_declarations(m));
  for (const KineticsModel& m : kinetics_models()) rows("kinetics", m.name.c_str(), m.parameters);
  return out;
}

}  // namespace millpbm
