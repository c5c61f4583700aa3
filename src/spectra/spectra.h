// Impact spectra per feed size class and partner type over the recording window (docs/science.md §5),
// the drum power / dissipation balance, and their file form spectra.h5 (layout in dem/README.md).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "src/spectra/impact.h"
#include "src/spectra/impact_summary.h"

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
  // The streamed summary of every impact (src/spectra/impact_summary.h), always present: what the rates use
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
  // Simulated time of the window's first step (the /impacts time_s count from the run's start):
  // the `window_start_s` attribute, written by the built-in engine; NaN where the file lacks it.
  double window_start_s = NAN;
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
// first read in a child process (src/spectra/spectra.cpp says why).
Spectra read_spectra_h5(const std::string& path);
// The same reader in this process, without the probe: what the fuzz target exercises, so that a
// fault in our code is not hidden in the child (tests/fuzz/README.md).
Spectra read_spectra_h5_in_process(const std::string& path);
// Everything but the per-class raw energies (whose size grows with the impacts): the header, the
// classes, the summaries. What a streamed reader of the /impacts table starts from.
Spectra read_spectra_h5_without_raw_energies(const std::string& path);

// The /impacts table of a spectra.h5 (built-in engine, [spectra] raw_impacts = true), read in
// chunks in file order (the order the impacts began, dem/contact_ledger.h), so that a pass over
// it holds O(chunk) impacts, never all of them (issue 22: the sequence form of `millpbm rates`).
// Only the columns a per-particle analysis needs. Throws InputError naming the file and the object.
struct ImpactChunk {
  std::vector<double> time_s;        // simulated time of the contact's first step (from the run's start)
  std::vector<std::int32_t> particle;    // engine index (balls first, then the feed)
  std::vector<std::int32_t> size_class;  // 1-based feed class, coarsest first
  std::vector<double> diameter_m, onset_J_per_kg, contact_work_J_per_kg;
  std::size_t size() const { return time_s.size(); }
};
class ImpactStream {
 public:
  explicit ImpactStream(const std::string& path, std::size_t chunk = std::size_t{1} << 16);
  ~ImpactStream();
  ImpactStream(const ImpactStream&) = delete;
  ImpactStream& operator=(const ImpactStream&) = delete;
  // The file without its raw energies (read_spectra_h5_without_raw_energies).
  const Spectra& header() const { return header_; }
  std::uint64_t size() const { return size_; }
  // The next chunk (replacing `chunk`'s contents); false, with `chunk` empty, at the end.
  bool next(ImpactChunk& chunk);

 private:
  struct Columns;
  std::string path_;
  std::size_t chunk_;
  Spectra header_;
  std::unique_ptr<Columns> columns_;
  std::uint64_t size_ = 0, read_ = 0;
};

}  // namespace millpbm::dem
