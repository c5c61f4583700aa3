// From a finished recording window of the engine to the impact spectra of dem/spectra.h (the
// impacts folded in by dem/spectra_accumulator.h, the run's counts and the energy balance).
#pragma once

#include "dem/mill_config.h"
#include "dem/spectra.h"
#include "dem/spectra_accumulator.h"

namespace millpbm::dem {

class Simulation;

// Builds the spectra from a simulation that has just stopped recording: its kept impacts, added to
// `streamed` (the impacts already folded in during the run) when given.
Spectra build_spectra(const Simulation& sim, const MillConfig& cfg, double mechanical_energy_change_J,
                      const SpectraAccumulator* streamed = nullptr);

}  // namespace millpbm::dem
