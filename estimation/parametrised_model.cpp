#include "estimation/parametrised_model.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "src/breakage.h"
#include "src/input_error.h"
#include "src/kinetics.h"
#include "src/selection.h"

namespace millpbm::estimation {
namespace {

constexpr double kSecondsPerMinute = 60.0;

// Default bounds are wide on purpose: they keep the Latin-hypercube starts and the optimiser in the
// region where the model is defined (Φ in [0, 1], positive exponents), not where we expect the answer.
std::vector<Parameter> breakage_parameters() {
  return {{"phi", "1", 0.5, 0.0, 1.0, false},
          {"gamma", "1", 1.0, 0.05, 3.0, false},
          {"beta", "1", 4.0, 0.5, 12.0, false},
          {"delta", "1", 0.0, -1.0, 1.0, false, true}};  // δ = 0 (normalisable B) unless freed
}

}  // namespace

double kinetics_value(KineticsForm form, double c, double f) {
  switch (form) {
    case KineticsForm::cushioning: return 1.0 / (1.0 + c * f);
    case KineticsForm::power: return std::pow(1.0 - f, c);
    default: return 1.0;
  }
}

double kinetics_dc(KineticsForm form, double c, double f) {
  switch (form) {
    case KineticsForm::cushioning: return -f / ((1.0 + c * f) * (1.0 + c * f));
    case KineticsForm::power: return f < 1.0 ? std::log(1.0 - f) * std::pow(1.0 - f, c) : 0.0;
    default: return 0.0;
  }
}

ParametrisedModel::ParametrisedModel(ModelDefinition definition)
    : definition_(std::move(definition)), grid_(SizeGrid::from_upper_edges(definition_.upper_edges_m)) {
  const std::size_t n = grid_.size();
  const std::string& m = definition_.model;
  if (m == "austin") {
    const double top_um = grid_.upper_m(0) * 1e6;
    defaults_ = {{"a_per_min", "1/min", 1.0, 1e-4, 1e3, true},
                 {"alpha", "1", 1.0, 0.0, 3.0, false},
                 {"mu_um", "um", 0.5 * top_um, 1e-3 * top_um, 1e3 * top_um, true},
                 {"lambda", "1", 2.0, 0.0, 10.0, false}};
  } else if (m == "free-k") {
    for (std::size_t i = 0; i + 1 < n; ++i)
      defaults_.push_back({fmt::format("k_{}_per_min", i + 1), "1/min", 0.1, 1e-8, 1e3, true});
  } else if (m == "vogel-peukert") {
    if (definition_.spectrum.frequency_per_s.size() < n - 1 || definition_.spectrum.energies_J_per_kg.size() < n - 1)
      throw InputError("model vogel-peukert: the DEM spectrum must cover every breaking class (--spectra)");
    defaults_ = {{"f_mat_kg_per_J_m", "kg/(J m)", 1.0, 1e-4, 1e4, true},
                 {"x_w_min_J_m_per_kg", "J m/kg", 0.01, 1e-8, 10.0, true}};
  } else {
    throw InputError(fmt::format("unknown model '{}'; expected austin, free-k or vogel-peukert", m));
  }
  breakage_first_ = defaults_.size();
  for (auto& p : breakage_parameters()) defaults_.push_back(p);
  if (definition_.kinetics != KineticsForm::first_order) {
    if (definition_.kinetics == KineticsForm::cushioning)
      defaults_.push_back({"kinetics_c", "1", 0.1, 0.0, 50.0, false});
    else
      defaults_.push_back({"kinetics_c", "1", 0.1, 0.0, 20.0, false});
  }
}

std::size_t ParametrisedModel::index_of(const std::string& name) const {
  for (std::size_t p = 0; p < defaults_.size(); ++p)
    if (defaults_[p].name == name) return p;
  return defaults_.size();
}

ModelInstance ParametrisedModel::instantiate(std::span<const double> v) const {
  const std::size_t n = grid_.size(), np = defaults_.size();
  if (v.size() != np) throw std::invalid_argument("wrong number of parameter values");
  for (std::size_t p = 0; p < np; ++p)
    if (!std::isfinite(v[p])) throw std::invalid_argument(defaults_[p].name + " is not finite");
  ModelInstance out;
  out.rate_per_s.assign(n, 0.0);
  out.drate_per_s.assign(np, std::vector<double>(n, 0.0));
  out.dbreakage.assign(np, {});
  std::shared_ptr<const SelectionFunction> selection;
  const std::string& m = definition_.model;
  if (m == "austin") {
    const double a_per_min = v[0], alpha = v[1], mu_um = v[2], lambda = v[3];
    AustinSelectionParams sp{a_per_min / kSecondsPerMinute, alpha, mu_um * 1e-6, lambda};
    selection = make_austin_selection(grid_, sp);
    selection->rates_per_s(0.0, out.rate_per_s);
    // k = a (x/x0)^α / (1 + u), u = (x/μ)^Λ: the derivatives below are of exactly that expression
    // (and of the Λ = 0 power law the selection function switches to).
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double x = grid_.representative_m(i), k = out.rate_per_s[i];
      out.drate_per_s[0][i] = k / a_per_min;
      out.drate_per_s[1][i] = k * std::log(x / kAustinReferenceSize_m);
      if (lambda > 0.0) {
        const double u = std::pow(x / (mu_um * 1e-6), lambda);
        out.drate_per_s[2][i] = k * lambda * u / (mu_um * (1.0 + u));
        out.drate_per_s[3][i] = -k * u * std::log(x / (mu_um * 1e-6)) / (1.0 + u);
      }
    }
  } else if (m == "free-k") {
    std::vector<double> k(n, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      k[i] = v[i] / kSecondsPerMinute;
      out.drate_per_s[i][i] = 1.0 / kSecondsPerMinute;
    }
    out.rate_per_s = k;
    selection = make_table_selection(grid_, k);
  } else {
    // Vogel–Peukert form A (SCIENCE.md §6): k_i = f_Mat x̄_i ν_i ⟨(E − W_min,i)⁺⟩, W_min,i = xW_min / x̄_i.
    const double f_mat = v[0], xw = v[1];
    std::vector<double> k(n, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double x = grid_.representative_m(i), w_min = xw / x;
      const auto& e = definition_.spectrum.energies_J_per_kg[i];
      double excess = 0.0, above = 0.0;
      for (double energy : e)
        if (energy > w_min) {
          excess += energy - w_min;
          above += 1.0;
        }
      const double count = e.empty() ? 1.0 : static_cast<double>(e.size());
      const double nu = definition_.spectrum.frequency_per_s[i];
      k[i] = f_mat * x * nu * excess / count;
      out.drate_per_s[0][i] = x * nu * excess / count;
      out.drate_per_s[1][i] = -f_mat * nu * above / count;
    }
    out.rate_per_s = k;
    selection = make_table_selection(grid_, k);
  }

  const std::size_t b0 = breakage_first_;
  AustinBreakageParams bp{v[b0], v[b0 + 1], v[b0 + 2], v[b0 + 3]};
  BreakageDistribution breakage = BreakageDistribution::austin(grid_, bp);
  // Dense ∂b/∂θ for θ = Φ, γ, β, δ from B_ij = Φ_j ρ^γ + (1 − Φ_j) ρ^β, ρ = x_i / x_{j+1},
  // Φ_j = Φ (x̄_j/x0)^(−δ), b_ij = B_ij − B_{i+1,j} (SCIENCE.md §4). O(n²), built once per evaluation.
  for (std::size_t q = 0; q < 4; ++q) out.dbreakage[b0 + q].assign(n * n, 0.0);
  for (std::size_t j = 0; j + 1 < n; ++j) {
    const double scale_j = std::pow(grid_.representative_m(j) / kAustinReferenceSize_m, -bp.delta);
    const double phi_j = bp.delta == 0.0 ? bp.phi : bp.phi * scale_j;
    const double dphi_j_dphi = bp.delta == 0.0 ? 1.0 : scale_j;
    const double dphi_j_ddelta = -phi_j * std::log(grid_.representative_m(j) / kAustinReferenceSize_m);
    auto dcum = [&](std::size_t i, double out4[4]) {
      // ∂B_ij/∂(Φ, γ, β, δ); B_{n+1, j} = 0 beyond the pan.
      if (i >= n) {
        out4[0] = out4[1] = out4[2] = out4[3] = 0.0;
        return;
      }
      const double rho = grid_.upper_m(i) / grid_.upper_m(j + 1);
      const double lr = std::log(rho);
      const double rg = std::pow(rho, bp.gamma), rb = std::pow(rho, bp.beta);
      out4[0] = (rg - rb) * dphi_j_dphi;
      out4[1] = phi_j * rg * lr;
      out4[2] = (1.0 - phi_j) * rb * lr;
      out4[3] = (rg - rb) * dphi_j_ddelta;
    };
    double hi[4], lo[4];
    dcum(j + 1, hi);
    for (std::size_t i = j + 1; i < n; ++i) {
      dcum(i + 1, lo);
      for (std::size_t q = 0; q < 4; ++q) out.dbreakage[b0 + q][i * n + j] = hi[q] - lo[q];
      for (std::size_t q = 0; q < 4; ++q) hi[q] = lo[q];
    }
  }

  PopulationKinetics kinetics;
  if (definition_.kinetics != KineticsForm::first_order) {
    out.kinetics_parameter = b0 + 4;
    out.kinetics_c = v[b0 + 4];
    std::shared_ptr<const EffectivenessFactor> factor = definition_.kinetics == KineticsForm::cushioning
                                                            ? std::shared_ptr<const EffectivenessFactor>(make_cushioning_factor(out.kinetics_c))
                                                            : std::shared_ptr<const EffectivenessFactor>(make_power_factor(out.kinetics_c));
    kinetics = make_population_kinetics(grid_, std::move(factor), definition_.kinetics_reference_m);
  }
  out.model = std::make_shared<BatchGrindingModel>(grid_, std::move(selection), std::move(breakage), std::move(kinetics));
  return out;
}

void ParametrisedModel::rhs_parameter_derivative(const ModelInstance& in, std::size_t p, std::span<const double> m,
                                                 std::span<double> out, std::span<double> scratch) {
  const std::size_t n = m.size();
  const BatchGrindingModel& model = *in.model;
  const PopulationKinetics& kin = model.kinetics();
  const double f = kin.first_order() ? 0.0 : kin.finer_fraction(m);
  const double kappa = kin.first_order() ? 1.0 : kin.factor->value(f);
  std::span<double> v = scratch.subspan(0, n), birth = scratch.subspan(n, n);
  std::fill(out.begin(), out.end(), 0.0);
  const auto& dk = in.drate_per_s[p];
  bool any_dk = false;
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = dk[i] * m[i];
    any_dk = any_dk || dk[i] != 0.0;
  }
  if (any_dk) {
    model.breakage().birth(v, birth);
    for (std::size_t i = 0; i < n; ++i) out[i] += kappa * (birth[i] - v[i]);
  }
  if (!in.dbreakage[p].empty()) {
    const auto& db = in.dbreakage[p];
    for (std::size_t j = 0; j < n; ++j) v[j] = in.rate_per_s[j] * m[j];
    for (std::size_t i = 1; i < n; ++i) {
      double s = 0.0;
      const double* row = db.data() + i * n;
      for (std::size_t j = 0; j < i; ++j) s += row[j] * v[j];
      out[i] += kappa * s;
    }
  }
  if (p == in.kinetics_parameter) {
    // Which form: recover it from the factor's name, set by src/kinetics.cpp.
    const KineticsForm form = kin.factor->name().find("cushion") != std::string::npos ? KineticsForm::cushioning : KineticsForm::power;
    const double dk_dc = kinetics_dc(form, in.kinetics_c, f);
    for (std::size_t j = 0; j < n; ++j) v[j] = in.rate_per_s[j] * m[j];
    model.breakage().birth(v, birth);
    for (std::size_t i = 0; i < n; ++i) out[i] += dk_dc * (birth[i] - v[i]);
  }
}

}  // namespace millpbm::estimation
