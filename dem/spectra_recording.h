// From a finished recording window of an engine to the impact spectra of src/spectra/spectra.h (the
// impacts folded in by dem/spectra_accumulator.h, the run's counts and the energy balance).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "dem/mill_config.h"
#include "src/spectra/spectra.h"
#include "dem/spectra_accumulator.h"

namespace millpbm::dem {

class Simulation;

// A recording window of any engine: what build_spectra needs besides the mill file.
struct RecordedWindow {
  std::string engine = "builtin";
  double window_s = 0.0, dt_s = 0.0;
  double window_start_s = NAN;  // simulated time at which the window began (Spectra::window_start_s)
  std::int64_t particles = 0;                 // balls + feed
  std::vector<std::int32_t> feed_size_class;  // per feed particle, 0-based
  std::vector<double> feed_diameter_m;        // per feed particle
  const std::vector<Impact>* impacts = nullptr;
  double drum_work_J = 0.0, dissipated_J = 0.0, mechanical_energy_change_J = 0.0, drum_speed_rad_per_s = 0.0;
  std::string power_method;  // Spectra::power_method
};

// Builds the spectra from a recorded window: its kept impacts, added to `streamed` (the impacts
// already folded in during the run) when given.
Spectra build_spectra(const RecordedWindow& window, const MillConfig& cfg, const SpectraAccumulator* streamed = nullptr);

// The same from a simulation that has just stopped recording.
Spectra build_spectra(const Simulation& sim, const MillConfig& cfg, double mechanical_energy_change_J,
                      const SpectraAccumulator* streamed = nullptr);

}  // namespace millpbm::dem
