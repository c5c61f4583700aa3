// DEM-predicted breakage rates from impact spectra (docs/science.md §6, Vogel & Peukert 2003): the
// selection function k_i of a size class from its collision frequency and energy distribution and
// the two size-independent material constants f_Mat and x W_min.
//
//   form A (damage accumulates):  k_i = f_Mat x̄_i nu_i <(E - W_min,i)+>_i
//   form B (memory-less impacts): k_i = nu_i <1 - exp(-f_Mat x̄_i (E - W_min,i)+)>_i
//   W_min,i = (x W_min) / x̄_i; each impact uses its own particle diameter for x.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "src/particle/material_parameters.h"
#include "src/spectra/spectra.h"

namespace millpbm {

// f_Mat [kg/(J m)] and x W_min [J m / kg], declared in src/particle/material_parameters.h.
using VogelPeukertMaterial = VogelPeukertConstants;

// Reads MATERIAL.toml with keys f_mat_kg_per_J_m and x_w_min_J_m_per_kg (InputError on bad input).
VogelPeukertMaterial load_vogel_peukert_material(const std::string& path);

enum class RateForm { kA, kB };
enum class ImpactEnergy { kOnset, kWork };

struct RateOptions {
  RateForm form = RateForm::kA;
  // Default: the contact work of the loading phase, which carries the energy of a particle nipped
  // between two balls (the onset energy misses it; dem/README.md "Which energy").
  ImpactEnergy energy = ImpactEnergy::kWork;
  bool threshold = true;  // false: x W_min = 0 (the "no threshold" analysis)
};

// The impacts on one class over a window.
struct ClassImpacts {
  double upper_m = 0.0, lower_m = 0.0, representative_m = 0.0;
  std::int64_t particles = 0;
  double window_s = 0.0;
  std::span<const double> energy_J_per_kg;  // one per impact
  std::span<const double> diameter_m;       // the impacted particle's own diameter, one per impact
  // Where the raw energies are not kept (energy_J_per_kg empty): the class's streamed summary
  // (src/spectra/impact_summary.h) of the chosen energy measure. summary_x_m = 0: the summary is of x·E with
  // each impact's own diameter (by_x_energy); > 0: it is of E (by_energy), every impact at this x.
  const dem::LogMoments* summary = nullptr;
  double summary_x_m = 0.0;
};

struct ClassRate {
  double upper_m = 0.0, lower_m = 0.0, representative_m = 0.0;
  std::int64_t particles = 0;
  double collision_freq_per_s = 0.0;        // nu_i, all impacts
  double above_threshold_freq_per_s = 0.0;  // impacts with E > W_min,i
  double rate_per_s = 0.0;                  // k_i
  double share_impacts_above = 0.0;         // fraction of impacts above threshold
  double share_energy_above = 0.0;          // fraction of the summed E carried by them
  // From a summary: a bound on |rate_per_s − the rate of the raw energies| (docs/science.md §6,
  // "Rates from the summary"); 0 for raw energies, which are exact.
  double rate_error_bound_per_s = 0.0;
};

ClassRate vogel_peukert_rate(const ClassImpacts& impacts, const VogelPeukertMaterial& material,
                             const RateOptions& options);

// Form A of one class and its derivatives by the two material constants, the one place it is
// written (the rates command, predict's vogel-peukert selection and the fit use it):
//   k = f_Mat w Σ_p (x_p E_p − xW_min)⁺,  ∂k/∂f_Mat = k / f_Mat,  ∂k/∂(xW_min) = −f_Mat w #{x_p E_p > xW_min},
// with w = 1/(N T) the weight of one impact (ν_i / impacts) and x_p the impacted particle's own
// diameter (`diameter_m`, one per impact) or, when `diameter_m` is empty, `class_size_m` for all.
struct FormARate {
  double rate_per_s = 0.0;
  double d_rate_d_f_mat = 0.0;    // 1/s per kg/(J m)
  double d_rate_d_x_w_min = 0.0;  // 1/s per J m/kg (a step where an impact crosses the threshold)
};
FormARate vogel_peukert_form_a(std::span<const double> energy_J_per_kg, std::span<const double> diameter_m,
                               double class_size_m, double impact_weight_per_s, const VogelPeukertMaterial& material);

// Form A from a class's summary (the same quantity as above, with a bounded error in the one bin that
// straddles the threshold; docs/science.md §6, "Rates from the summary"). `x_m` as in ClassImpacts:
// 0 for a summary of x·E, else the diameter every impact of a summary of E is taken at.
FormARate vogel_peukert_form_a(const dem::LogMoments& summary, double x_m, double impact_weight_per_s,
                               const VogelPeukertMaterial& material);

// Both forms from a summary, with the bound on the error: k_i = weight · Σ_q g(x_q E_q − x·W_min)
// evaluated bin by bin; only bins that straddle the threshold (and, for form B, the curvature of
// 1 − e^(−z) within a bin) are approximated.
struct SummaryRate {
  double rate_per_s = 0.0;
  double error_bound_per_s = 0.0;
  double impacts_above = 0.0;  // exact but for a straddling bin, where its derivative-consistent estimate
  double energy_above_J_per_kg = 0.0;
  double energy_total_J_per_kg = 0.0;
  double impacts = 0.0;
};
SummaryRate vogel_peukert_summary_rate(const dem::LogMoments& summary, double x_m, double impact_weight_per_s,
                                       const VogelPeukertMaterial& material, RateForm form);

// Rates of every class of a spectra file, coarsest first: from the raw energies where the file
// keeps them, else from the summary.
std::vector<ClassRate> vogel_peukert_rates(const dem::Spectra& spectra, const VogelPeukertMaterial& material,
                                           const RateOptions& options);
// The same from the summary even where the raw energies are kept (to measure the summary's error).
std::vector<ClassRate> vogel_peukert_rates_from_summary(const dem::Spectra& spectra,
                                                        const VogelPeukertMaterial& material,
                                                        const RateOptions& options);

// The summary of `energy` for a class (src/spectra/spectra.h); InputError when the spectra lack the measure
// (imported without contact_work_J_per_kg).
const dem::EnergySummary& class_summary(const dem::Spectra& spectra, const dem::ClassSpectrum& c, ImpactEnergy energy);
void require_energy(const dem::Spectra& spectra, ImpactEnergy energy);

// Closed forms for an exponential spectrum of mean theta (docs/science.md §6 oracle).
double exponential_spectrum_rate_A_per_s(double x_m, double f_mat, double w_min_J_per_kg, double theta_J_per_kg,
                                         double nu_per_s);
double exponential_spectrum_rate_B_per_s(double x_m, double f_mat, double w_min_J_per_kg, double theta_J_per_kg,
                                         double nu_per_s);

// Writes DIR/dem_rates.csv (class,upper_um,lower_um,representative_um,particles,collision_freq_per_s,
// above_threshold_freq_per_s,rate_per_s; classes from 1 at the coarsest; sizes in µm, the DEM's
// time axis in seconds, every number the shortest text that reads back exactly).
void write_rates_csv(const std::vector<ClassRate>& rates, const std::string& path);

}  // namespace millpbm
