// The two kinetics that multiply every k_i by κ(F; c), F the mass fraction at or below a reference
// size (cushioning, power): their shared parameters and build. Private to src/pbm/kinetics_models.
#pragma once

#include "src/common/units.h"
#include "src/pbm/kinetics_table.h"

namespace millpbm::factor_kinetics {

// kinetics_c in [0, c_upper] (0 is first order) and the reference size kinetics_reference_um.
std::vector<ParameterSpec> factor_parameters(double c_upper);

template <std::unique_ptr<EffectivenessFactor> (*Factor)(double)>
PopulationKinetics build(const SizeGrid& grid, std::span<const double> values) {
  try {
    return make_population_kinetics(grid, Factor(values[0]), values[1] * units::kMetresPerMicrometre);
  } catch (const std::invalid_argument& e) {
    throw KineticsParameterError(1, e.what());  // c is any value >= 0; the reference must be a size of the grid
  }
}

}  // namespace millpbm::factor_kinetics
