// The impact table: one row per impact on a feed particle, a CSV file that any DEM code can export,
// and its import into the spectra of src/spectra/spectra.h (`millpbm impacts`, dem/README.md "Impact
// tables"). The columns are exactly
//
//   time_s,particle,diameter_m,partner_type,normal_speed_m_per_s,reduced_mass_kg,contact_work_J_per_kg
//
// (the last optional), after `# key: value` header lines that give the recording window and the
// particle counts. The onset energy of each impact is computed from its normal approach speed and
// reduced mass with the built-in engine's convention (docs/science.md §5).
#pragma once

#include <string>
#include <vector>

#include "src/spectra/impact.h"
#include "dem/mill_config.h"
#include "src/spectra/spectra.h"

namespace millpbm::dem {

// What the header of an impact table says.
struct ImpactTableHeader {
  double window_s = 0.0;                       // `window_s`: the recording window [s] (required)
  std::int64_t particles = 0, balls = 0;       // `particles` (all), `balls` (required)
  std::vector<std::int64_t> class_particles;   // `class_particles`: N_i per feed class, coarsest first
  std::vector<double> class_representative_m;  // `class_representative_m`: mean diameters (optional)
  double dt_s = 0.0;                           // `dt_s`: the DEM time step (optional, informative)
  std::string engine;                          // `engine`: the code that exported it (optional, free text)
};

// Reads `table_path` against the mill file `cfg` (feed classes, feed density, spectra bins, onset
// convention) and returns the spectra, with the raw energies when cfg.spectra.raw_impacts. Throws
// InputError "file:line:column: ..." for a malformed header or row, naming the column and what was
// expected.
Spectra import_impact_table(const std::string& table_path, const MillConfig& cfg);

// Writes `impacts` (as the built-in engine records them) as an impact table with `header`: the
// inverse of the import, for tests and for moving the built-in engine's impacts to other tools.
void write_impact_table(const std::string& path, const ImpactTableHeader& header, const std::vector<Impact>& impacts,
                        bool with_contact_work = true);

// Writes the raw impacts of a run (`s.raw_impacts`, kept with [spectra] raw_impacts = true) as an
// impact table whose header comes from `s` (window, particle counts, N_i and mean diameters per
// class, dt): `DIR/impacts.csv` of `millpbm dem` with [spectra] impact_table = true.
void write_spectra_impact_table(const Spectra& s, const std::string& path);

}  // namespace millpbm::dem
