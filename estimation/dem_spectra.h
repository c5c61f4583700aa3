// The bridge from DEM impact spectra (dem/spectra.h, `spectra.h5`) to estimation: the mill side of
// the vogel-peukert model on the fit's model grid, and the DEM-predicted k_i (src/vogel_peukert_rates.h,
// form A) beside the fitted ones, with and without the threshold.
#pragma once

#include <filesystem>
#include <vector>

#include "estimation/parametrised_model.h"
#include "src/size_grid.h"

namespace millpbm::estimation {

// Which impact energy the spectra contribute (the rates module's default is the contact work).
enum class SpectrumEnergy { contact_work, onset };

// Reads `path` and returns ν_i, the energies and the diameters of every breaking class of `grid`,
// matching classes by their edges (relative tolerance 1e-6). Throws InputError naming the file and
// the classes the spectra do not cover: the vogel-peukert model needs every breaking class.
ImpactSpectrum read_impact_spectrum(const std::filesystem::path& path, const SizeGrid& grid,
                                    SpectrumEnergy energy = SpectrumEnergy::contact_work);

// DEM-predicted rates per class of `grid` (NaN where the spectra have no such class), in 1/min,
// from src/vogel_peukert_rates.h form A with the given material constants.
struct DemRates {
  std::vector<double> rate_per_min;               // with the threshold x W_min
  std::vector<double> rate_no_threshold_per_min;  // x W_min = 0 (the analysis SCIENCE.md §1(b) calls wrong)
  double f_mat_kg_per_J_m = 0.0, x_w_min_J_m_per_kg = 0.0;
};
DemRates dem_rates(const std::filesystem::path& path, const SizeGrid& grid, double f_mat_kg_per_J_m,
                   double x_w_min_J_m_per_kg, SpectrumEnergy energy = SpectrumEnergy::contact_work);

}  // namespace millpbm::estimation
