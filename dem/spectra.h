// Impact spectra per feed size class and partner type over the recording window (docs/science.md §5),
// the drum power / dissipation balance, and their file form spectra.h5 (layout in dem/README.md).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "dem/impact.h"
#include "dem/impact_summary.h"

namespace millpbm::dem {

struct ClassSpectrum {
  double upper_m = 0.0, lower_m = 0.0, representative_m = 0.0;  // class edges and mean diameter
  std::int64_t particles = 0;                                   // N_i
  std::array<std::int64_t, kPartnerTypes> impacts{};            // by partner type: ball, wall, feed
  // Raw energies of every impact on the class (needed by the rate models: the mean of (E - W_min)+
  // cannot be recovered from a histogram), with the particle's own diameter and the partner type.
  std::vector<double> onset_J_per_kg, contact_work_J_per_kg, diameter_m;
  std::vector<std::int8_t> partner_type, complete;
  // Histograms [partner][bin] of the two measures on the shared log bins; below/above the range in
  // the under/overflow counters.
  std::vector<std::int64_t> onset_histogram, work_histogram;
  std::array<std::int64_t, kPartnerTypes> onset_underflow{}, onset_overflow{}, work_underflow{}, work_overflow{};
  // The streamed summary of every impact (dem/impact_summary.h), always present: what the rates use
  // when the raw energies above are not kept ([spectra] raw_impacts = false, the default). Of the
  // onset energy in the file's onset_convention, and of the contact work.
  EnergySummary onset_summary, work_summary;
  // Whether the raw energies are kept (false: the vectors above are empty and only the summary counts).
  bool raw_energies = true;

  // nu_i = impacts / (N_i T) [1/s], for one partner type or all (partner = -1).
  double collision_freq_per_s(double window_s, int partner = -1) const;
};

struct Spectra {
  std::string mill_file;
  std::string onset_convention = "reduced_mass";
  // What produced the impacts: "builtin" (dem/simulation.h), "liggghts" (dem/liggghts_run.h) or
  // "table" (`millpbm impacts`). Files written before the attribute existed read as "builtin".
  std::string engine = "builtin";
  bool has_contact_work = true;  // false: imported from a table without contact_work_J_per_kg
  double window_s = 0.0;
  double dt_s = 0.0;
  std::int64_t steps = 0;
  std::int64_t particles = 0, feed_particles = 0, balls = 0;
  std::vector<double> bin_edges_J_per_kg;
  std::vector<ClassSpectrum> classes;  // coarsest first
  // Energy balance over the window.
  double drum_work_J = 0.0, dissipated_J = 0.0, mechanical_energy_change_J = 0.0;
  double drum_speed_rad_per_s = 0.0;
  // How the drum work was measured (`/power` attribute `method`); NaN in the numbers above means
  // "not measured by this engine" (the LIGGGHTS engine has no dissipation), never 0.
  std::string power_method;
  double power_W() const { return window_s > 0 ? drum_work_J / window_s : 0.0; }
  double dissipation_W() const { return window_s > 0 ? dissipated_J / window_s : 0.0; }
  double torque_N_m() const { return drum_speed_rad_per_s > 0 ? power_W() / drum_speed_rad_per_s : 0.0; }
  std::vector<Impact> raw_impacts;  // only when SpectraOptions::raw_impacts
};

// A copy of `raw` with its summaries made from its raw energies (each impact at its own diameter,
// or at representative_m where the diameters are missing): for spectra built in memory or read from a
// version 1 file.
ClassSpectrum with_summary(const ClassSpectrum& raw);

// Writes spectra.h5 to `path` directly. `millpbm dem` writes it into its output set's staging
// folder (src/common/output_set.h), which makes the whole set appear at once.
void write_spectra_h5(const Spectra& s, const std::string& path);
// Reads spectra.h5 (all but the raw impact table). Throws millpbm::InputError naming the file and
// the missing or malformed object, also for a damaged file that crashes libhdf5 itself: the file is
// first read in a child process (dem/spectra.cpp says why).
Spectra read_spectra_h5(const std::string& path);
// The same reader in this process, without the probe: what the fuzz target exercises, so that a
// fault in our code is not hidden in the child (tests/fuzz/README.md).
Spectra read_spectra_h5_in_process(const std::string& path);

}  // namespace millpbm::dem
