// From a finished recording window of the engine to the impact spectra of dem/spectra.h: the
// feed-class edges, the per-class impact lists and the log-binned histograms.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dem/mill_config.h"
#include "dem/spectra.h"

namespace millpbm::dem {

class Simulation;

// Class edges of the feed classes: geometric midpoints between neighbouring diameters, the top
// and bottom edges a half class step beyond (a factor sqrt(2) for a single class).
void feed_class_edges(const std::vector<SizeClass>& feed, std::vector<double>& upper_m, std::vector<double>& lower_m);

// Builds the spectra from a simulation that has just stopped recording.
Spectra build_spectra(const Simulation& sim, const MillConfig& cfg, double mechanical_energy_change_J);

// A recording window of any engine: what build_spectra needs besides the mill file.
struct RecordedWindow {
  std::string engine = "builtin";
  double window_s = 0.0, dt_s = 0.0;
  std::int64_t particles = 0;                 // balls + feed
  std::vector<std::int32_t> feed_size_class;  // per feed particle, 0-based
  std::vector<double> feed_diameter_m;        // per feed particle
  const std::vector<Impact>* impacts = nullptr;
  double drum_work_J = 0.0, dissipated_J = 0.0, mechanical_energy_change_J = 0.0, drum_speed_rad_per_s = 0.0;
};
Spectra build_spectra(const RecordedWindow& window, const MillConfig& cfg);

}  // namespace millpbm::dem
