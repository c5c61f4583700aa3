// From a finished recording window of the engine to the impact spectra of dem/spectra.h: the
// feed-class edges, the per-class impact lists and the log-binned histograms.
#pragma once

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

}  // namespace millpbm::dem
