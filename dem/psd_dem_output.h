// The outputs of a DEM run with breakage (issue 9): DIR/psd_dem.csv, the PSD time series in
// `millpbm fit`'s class-table format, and DIR/psd_dem.h5, the same table (in the layout the fit's
// HDF5 reader accepts too), the mass balance per time and every breakage event. Layouts in
// dem/README.md, "Breakage".
#pragma once

#include <string>

#include "dem/particle_breakage.h"

namespace millpbm::dem {

// `# quantity: retained_fraction`, `upper_um,lower_um,t_0_s,t_<seconds>_s,...`, one row per sieve
// class (coarsest first, the pan last with lower edge 0); every time column sums to 1.
void write_psd_dem_csv(const BreakageState& state, const std::string& mill_file, const std::string& path);
void write_psd_dem_h5(const BreakageState& state, const std::string& mill_file, double max_fragment_speed_m_per_s,
                      const std::string& path);

}  // namespace millpbm::dem
