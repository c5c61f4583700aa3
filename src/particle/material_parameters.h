// The material constants of the particle-scale breakage models, declared once (src/common/parameter_spec.h)
// and read once: a MATERIAL.toml for `millpbm rates`, a mill's [breakage] table, the PBM's
// `[selection] model = "vogel-peukert"` and the fit's vogel-peukert model all take them from here,
// so each constant has one key, one unit and one validation rule everywhere.
#pragma once

#include <vector>

#include "src/common/parameter_spec.h"
#include "src/common/toml_reader.h"
#include "src/particle/ufrj_strength.h"

namespace millpbm {

// Vogel & Peukert's two constants (docs/science.md §6).
struct VogelPeukertConstants {
  double f_mat_kg_per_J_m = 0.0;    // f_Mat [kg/(J m)], > 0
  double x_w_min_J_m_per_kg = 0.0;  // x·W_min [J m/kg], >= 0
};
// f_mat_kg_per_J_m, x_w_min_J_m_per_kg (with the fit's starts and bounds).
const std::vector<ParameterSpec>& vogel_peukert_parameters();
VogelPeukertConstants read_vogel_peukert_constants(TableReader& table);

// The UFRJ strength and damage constants (docs/science.md §6b): e_inf_J_per_kg, d0_m, phi_size,
// sigma_ln, e_max_ratio (> 1), gamma_damage. Not fitted (yet): no starts or bounds.
const std::vector<ParameterSpec>& ufrj_parameters();
dem::UfrjMaterial read_ufrj_material(TableReader& table);

}  // namespace millpbm
