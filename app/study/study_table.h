// What a study reports per variant and feed class: the Vogel–Peukert rates of the variant's
// spectra.h5 (the same library call as `millpbm rates`), the shares above threshold, the drum power
// and the energy measures derived from it; and their file form DIR/study.csv.
//
// Energy (docs/science.md §7 gives the drum power P = drum work / window):
//   specific energy input per minute of grinding  e = P · 60 s / M_feed  [J/kg per min]
//                                                   = P / (60 · M_feed)   [kWh/t per min] (1 kWh/t = 3600 J/kg)
//   Herbst–Fuerstenau energy-specific rate          k_i^E = k_i · M_feed / P [kg/J] = 3600 · k_i · M_feed / P [t/kWh]
// with M_feed the mass of the feed charge (the mill file's feed particles), P in W and k_i in 1/s.
#pragma once

#include <string>
#include <vector>

#include "dem/mill_config.h"
#include "src/spectra/spectra.h"
#include "src/rates/vogel_peukert_rates.h"
#include "app/study/study_file.h"

namespace millpbm::study {

// One variant's results, per feed class coarsest first.
struct VariantResult {
  int index = 0;
  std::string parameter, value;  // study.csv's `parameter` and `value`
  double power_W = 0.0;          // drum power over the recording window
  double feed_mass_kg = 0.0;     // M_feed
  double window_s = 0.0;
  // Form A and B with the threshold, A without it (contact-work energy, the `millpbm rates` default),
  // and form A with the onset energy, with and without the threshold (the threshold study's second
  // energy measure).
  std::vector<ClassRate> rate_a, rate_b, rate_a_no_threshold, rate_a_onset, rate_a_onset_no_threshold;
  // The contact-work spectrum of each class, all partners: counts per bin of bin_edges_J_per_kg
  // (under/overflow left out), for the report.
  std::vector<double> bin_edges_J_per_kg;
  std::vector<std::vector<double>> work_histogram;

  // e = P / (60 M_feed) in kWh/t per minute of grinding (header).
  double specific_energy_kWh_per_t_per_min() const;
  // k^E = 3600 k M_feed / P in t/kWh (header); nan without power.
  double energy_specific_rate_t_per_kWh(double rate_per_s) const;
};

// M_feed: the summed mass of the mill file's feed particles (each class's count at its diameter, or
// its explicit particle diameters), at the feed material's density.
double feed_mass_kg(const dem::MillConfig& mill);

// The results of one variant from its spectra and the study's material.
VariantResult variant_result(const StudyVariant& variant, const dem::Spectra& spectra,
                             const VogelPeukertMaterial& material, double feed_mass);

// The text of study.csv: exactly the columns first
//   variant,parameter,value,class,representative_um,particles,collision_freq_per_s,
//   above_threshold_freq_per_s,impact_share_above_threshold,energy_share_above_threshold,
//   rate_A_per_s,rate_B_per_s,rate_no_threshold_per_s,power_W,specific_energy_kWh_per_t_per_min
// then feed_mass_kg,rate_A_onset_per_s,rate_no_threshold_onset_per_s,energy_rate_A_t_per_kWh.
// The frequencies and shares are those of form A with the threshold (contact work); rate_no_threshold
// is form A without it. Numbers in their shortest round-trip form, so study.csv carries the exact
// doubles `millpbm rates` computes. Text fields are quoted when they hold a comma or a quote.
std::string study_csv(const std::vector<VariantResult>& results);

}  // namespace millpbm::study
