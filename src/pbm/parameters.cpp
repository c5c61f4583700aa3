#include "src/pbm/parameters.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "src/common/units.h"
#include "src/pbm/component_tables.h"
#include "src/pbm/kinetics_table.h"

namespace millpbm {
namespace {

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

const std::vector<ParameterSpec>& selection_declarations(std::string_view model) {
  const SelectionModel* m = find_selection_model(model);
  return m != nullptr && !m->parameters.empty() ? m->parameters : kNone;
}

const std::vector<ParameterSpec>& breakage_declarations(std::string_view model) {
  const BreakageModel* m = find_breakage_model(model);
  return m != nullptr && !m->parameters.empty() ? m->parameters : kNone;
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
  const SelectionModel* m = find_selection_model(model);
  if (m == nullptr || m->build == nullptr)
    throw std::invalid_argument("no closed-form rates for selection model '" + std::string(model) + "'");
  return m->build(grid, v);
}

BreakageDistribution breakage_from_parameters(std::string_view model, const SizeGrid& grid, std::span<const double> v) {
  const BreakageModel* m = find_breakage_model(model);
  if (m == nullptr || m->build == nullptr)
    throw std::invalid_argument("unknown breakage model '" + std::string(model) + "'");
  return m->build(grid, v);
}

void cumulative_breakage_derivative(std::string_view model, const SizeGrid& grid, std::span<const double> v,
                                    std::size_t i, std::size_t j, std::span<double> out) {
  std::fill(out.begin(), out.end(), 0.0);
  if (i <= j) return;
  const BreakageModel* m = find_breakage_model(model);
  if (m == nullptr || m->cumulative_derivative == nullptr)
    throw std::invalid_argument("unknown breakage model '" + std::string(model) + "'");
  m->cumulative_derivative(grid, v, i, j, out);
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
  for (const SelectionModel& m : selection_models()) rows("selection", m.name.c_str(), m.parameters);
  for (const BreakageModel& m : breakage_models()) rows("breakage", m.name.c_str(), m.parameters);
  for (const KineticsModel& m : kinetics_models()) rows("kinetics", m.name.c_str(), m.parameters);
  return out;
}

}  // namespace millpbm
