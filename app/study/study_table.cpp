#include "app/study/study_table.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "src/common/csv_number.h"

namespace millpbm::study {
namespace {

double sphere_mass_kg(double diameter_m, double density_kg_m3) {
  return density_kg_m3 * std::numbers::pi / 6.0 * diameter_m * diameter_m * diameter_m;
}

// The shortest text that reads back as the same double.
std::string exact(double v) { return csv_number(v); }

std::string csv_text(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

constexpr double kSecondsPerMinute = 60.0;
constexpr double kJoulesPerKWh = 3.6e6;
constexpr double kKgPerTonne = 1000.0;

}  // namespace

double VariantResult::specific_energy_kWh_per_t_per_min() const {
  if (!(feed_mass_kg > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double J_per_kg_per_min = power_W * kSecondsPerMinute / feed_mass_kg;
  return J_per_kg_per_min * kKgPerTonne / kJoulesPerKWh;  // = P / (60 M_feed)
}

double VariantResult::energy_specific_rate_t_per_kWh(double rate_per_s) const {
  if (!(power_W > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double kg_per_J = rate_per_s * feed_mass_kg / power_W;
  return kg_per_J * kJoulesPerKWh / kKgPerTonne;  // = 3600 k M_feed / P
}

double feed_mass_kg(const dem::MillConfig& mill) {
  const double rho = mill.materials[static_cast<std::size_t>(mill.feed_material)].density_kg_m3;
  double mass = 0.0;
  for (const dem::SizeClass& c : mill.feed) {
    if (c.particle_diameters_m.empty())
      mass += static_cast<double>(c.count) * sphere_mass_kg(c.diameter_m, rho);
    else
      for (double d : c.particle_diameters_m) mass += sphere_mass_kg(d, rho);
  }
  return mass;
}

VariantResult variant_result(const StudyVariant& variant, const dem::Spectra& spectra,
                             const VogelPeukertMaterial& material, double feed_mass) {
  VariantResult r;
  r.index = variant.index;
  r.parameter = variant.parameter_column();
  r.value = variant.value_column();
  r.power_W = spectra.power_W();
  r.feed_mass_kg = feed_mass;
  r.window_s = spectra.window_s;
  // Exactly what `millpbm rates` computes for each option set (app/cli/dem_command.cpp).
  auto rates = [&](RateForm form, ImpactEnergy energy, bool threshold) {
    RateOptions opt;
    opt.form = form;
    opt.energy = energy;
    opt.threshold = threshold;
    return vogel_peukert_rates(spectra, material, opt);
  };
  r.rate_a = rates(RateForm::kA, ImpactEnergy::kWork, true);
  r.rate_b = rates(RateForm::kB, ImpactEnergy::kWork, true);
  r.rate_a_no_threshold = rates(RateForm::kA, ImpactEnergy::kWork, false);
  r.rate_a_onset = rates(RateForm::kA, ImpactEnergy::kOnset, true);
  r.rate_a_onset_no_threshold = rates(RateForm::kA, ImpactEnergy::kOnset, false);
  r.bin_edges_J_per_kg = spectra.bin_edges_J_per_kg;
  const std::size_t bins = spectra.bin_edges_J_per_kg.empty() ? 0 : spectra.bin_edges_J_per_kg.size() - 1;
  for (const dem::ClassSpectrum& c : spectra.classes) {
    std::vector<double> h(bins, 0.0);
    for (int p = 0; p < dem::kPartnerTypes; ++p)
      for (std::size_t b = 0; b < bins; ++b) {
        const std::size_t at = static_cast<std::size_t>(p) * bins + b;
        if (at < c.work_histogram.size()) h[b] += static_cast<double>(c.work_histogram[at]);
      }
    r.work_histogram.push_back(std::move(h));
  }
  return r;
}

std::string study_csv(const std::vector<VariantResult>& results) {
  std::string out =
      "variant,parameter,value,class,representative_um,particles,collision_freq_per_s,above_threshold_freq_per_s,"
      "impact_share_above_threshold,energy_share_above_threshold,rate_A_per_s,rate_B_per_s,rate_no_threshold_per_s,"
      "power_W,specific_energy_kWh_per_t_per_min,feed_mass_kg,rate_A_onset_per_s,rate_no_threshold_onset_per_s,"
      "energy_rate_A_t_per_kWh\n";
  for (const VariantResult& v : results)
    for (std::size_t i = 0; i < v.rate_a.size(); ++i) {
      const ClassRate& a = v.rate_a[i];
      out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", v.index, csv_text(v.parameter),
                         csv_text(v.value), i + 1, csv_number_um(a.representative_m), a.particles,
                         exact(a.collision_freq_per_s), exact(a.above_threshold_freq_per_s),
                         exact(a.share_impacts_above), exact(a.share_energy_above), exact(a.rate_per_s),
                         exact(v.rate_b[i].rate_per_s), exact(v.rate_a_no_threshold[i].rate_per_s), exact(v.power_W),
                         exact(v.specific_energy_kWh_per_t_per_min()), exact(v.feed_mass_kg),
                         exact(v.rate_a_onset[i].rate_per_s), exact(v.rate_a_onset_no_threshold[i].rate_per_s),
                         exact(v.energy_specific_rate_t_per_kWh(a.rate_per_s)));
    }
  return out;
}

}  // namespace millpbm::study
