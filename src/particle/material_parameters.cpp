#include "src/particle/material_parameters.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace millpbm {
namespace {

constexpr double kRequired = std::numeric_limits<double>::quiet_NaN();

ParameterSpec constant(const char* key, const char* unit, ParameterDomain domain, const char* meaning) {
  ParameterSpec s = declare_parameter(key, key, unit, 1.0, domain, kRequired, 0.0, 0.0, 0.0, false, meaning);
  s.fitted = false;
  return s;
}

}  // namespace

const std::vector<ParameterSpec>& vogel_peukert_parameters() {
  static const std::vector<ParameterSpec> specs{
      declare_parameter("f_mat_kg_per_J_m", "f_mat_kg_per_J_m", "kg/(J m)", 1.0, ParameterDomain::kPositive, kRequired,
                        1.0, 1e-4, 1e4, true, "f_Mat: the material's breakage propensity per unit size and specific energy"),
      declare_parameter("x_w_min_J_m_per_kg", "x_w_min_J_m_per_kg", "J m/kg", 1.0, ParameterDomain::kNonNegative,
                        kRequired, 0.01, 1e-8, 10.0, true,
                        "x·W_min: the threshold energy times size; W_min,i = x·W_min / x̄_i"),
  };
  return specs;
}

VogelPeukertConstants read_vogel_peukert_constants(TableReader& table) {
  const std::vector<ParameterSpec>& specs = vogel_peukert_parameters();
  return {read_parameter(table, specs[0]), read_parameter(table, specs[1])};
}

const std::vector<ParameterSpec>& ufrj_parameters() {
  static const std::vector<ParameterSpec> specs{
      constant("e_inf_J_per_kg", "J/kg", ParameterDomain::kPositive, "E∞: the median fracture energy of a very large particle"),
      constant("d0_m", "m", ParameterDomain::kNonNegative, "d0: the size below which particles get markedly stronger"),
      constant("phi_size", "1", ParameterDomain::kNonNegative, "φ: the exponent of that size effect"),
      constant("sigma_ln", "1", ParameterDomain::kNonNegative, "σ: the log standard deviation of E* (0: one strength per size)"),
      constant("e_max_ratio", "1", ParameterDomain::kAny, "r_max = E_max / E50, > 1: the truncation of the strengths"),
      constant("gamma_damage", "1", ParameterDomain::kPositive, "γ: the damage accumulation coefficient"),
  };
  return specs;
}

dem::UfrjMaterial read_ufrj_material(TableReader& table) {
  const std::vector<ParameterSpec>& s = ufrj_parameters();
  dem::UfrjMaterial u;
  u.e_inf_J_per_kg = read_parameter(table, s[0]);
  u.d0_m = read_parameter(table, s[1]);
  u.phi_size = read_parameter(table, s[2]);
  u.sigma_ln = read_parameter(table, s[3]);
  u.e_max_ratio = read_parameter(table, s[4]);
  if (!(u.e_max_ratio > 1.0) || std::isinf(u.e_max_ratio))
    table.fail("e_max_ratio", fmt::format("expected a finite E_max / E50 > 1, got {}", u.e_max_ratio));
  u.gamma_damage = read_parameter(table, s[5]);
  return u;
}

}  // namespace millpbm
