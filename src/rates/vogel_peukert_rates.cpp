#include "src/rates/vogel_peukert_rates.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "src/common/csv_number.h"
#include "src/common/input_error.h"
#include "src/common/toml_reader.h"
#include "src/particle/vogel_peukert.h"

namespace millpbm {

VogelPeukertMaterial load_vogel_peukert_material(const std::string& path) {
  const toml::table root = read_toml_file(path);
  TableReader t(&root, "", path);
  const VogelPeukertMaterial m = read_vogel_peukert_constants(t);
  t.text_or("name", "");  // free text for the user, not used
  t.text_or("source", "");
  t.finish();
  return m;
}

FormARate vogel_peukert_form_a(std::span<const double> energy, std::span<const double> diameter_m, double class_size_m,
                               double weight, const VogelPeukertMaterial& material) {
  const double xw = material.x_w_min_J_m_per_kg;
  const bool own = diameter_m.size() == energy.size();
  double excess = 0.0, above = 0.0;
  for (std::size_t p = 0; p < energy.size(); ++p) {
    // (x E − xW_min)⁺ = x (E − W_min(x))⁺ with W_min(x) = xW_min / x (docs/science.md §6).
    const double ex = (own ? diameter_m[p] : class_size_m) * energy[p] - xw;
    if (ex > 0.0) {
      excess += ex;
      above += 1.0;
    }
  }
  FormARate r;
  r.rate_per_s = material.f_mat_kg_per_J_m * weight * excess;
  r.d_rate_d_f_mat = weight * excess;
  r.d_rate_d_x_w_min = -material.f_mat_kg_per_J_m * weight * above;
  return r;
}

SummaryRate vogel_peukert_summary_rate(const dem::LogMoments& m, double x_m, double weight,
                                       const VogelPeukertMaterial& material, RateForm form) {
  // In the summary's variable v: the excess x E − x·W_min is s (v − c) (docs/science.md §6).
  const double s = x_m > 0.0 ? x_m : 1.0;
  const double c = material.x_w_min_J_m_per_kg / s;
  const double fs = material.f_mat_kg_per_J_m * s;
  auto g = [&](double v) { return vogel_peukert_probability_of_excess(material.f_mat_kg_per_J_m, s * (v - c)); };
  double est = 0.0, err = 0.0, above = 0.0, e_above = 0.0, e_total = 0.0;
  for (std::size_t k = 0; k < m.count.size(); ++k) {
    if (m.count[k] == 0) continue;
    const auto n = static_cast<double>(m.count[k]);
    const double lo = m.min_v[k], hi = m.max_v[k], mean = m.sum_v[k] / n;
    e_total += m.sum_energy[k];
    if (hi <= c) continue;  // every impact at or below the threshold
    if (lo > c) {           // every impact above: form A exact, form B between Jensen and the chord
      above += n;
      e_above += m.sum_energy[k];
      if (form == RateForm::kA) {
        est += fs * (m.sum_v[k] - n * c);
      } else if (hi == lo) {
        est += n * g(lo);
      } else {
        const double upper = n * g(mean);
        const double lower = n * (g(lo) + (mean - lo) * (g(hi) - g(lo)) / (hi - lo));
        est += 0.5 * (upper + lower);
        err += 0.5 * (upper - lower);
      }
      continue;
    }
    // The bin straddles the threshold (lo <= c < hi): Σ (v − c)+ lies between Jensen's n (mean − c)+
    // and the chord n (mean − lo)(hi − c)/(hi − lo); the midpoint is the estimate.
    const double lower = n * std::max(0.0, mean - c);
    const double upper = n * (mean - lo) * (hi - c) / (hi - lo);
    const double share = 0.5 * ((mean > c ? 1.0 : 0.0) + (mean - lo) / (hi - lo));  // −d(estimate)/dc / n
    above += n * share;
    e_above += m.sum_energy[k] * share;
    if (form == RateForm::kA) {
      est += fs * 0.5 * (upper + lower);
      err += fs * 0.5 * (upper - lower);
    } else {
      // 1 − e^(−z) lies between κ z and z for 0 <= z <= z_max (concave through 0), κ = (1 − e^(−z_max))/z_max.
      const double z_max = fs * (hi - c);
      const double kappa = z_max > 0.0 ? -std::expm1(-z_max) / z_max : 1.0;
      est += 0.5 * fs * (kappa * lower + upper);
      err += 0.5 * fs * (upper - kappa * lower);
    }
  }
  SummaryRate r;
  r.rate_per_s = weight * est;
  r.error_bound_per_s = weight * err;
  r.impacts_above = above;
  r.energy_above_J_per_kg = e_above;
  r.energy_total_J_per_kg = e_total;
  r.impacts = static_cast<double>(m.impacts());
  return r;
}

FormARate vogel_peukert_form_a(const dem::LogMoments& summary, double x_m, double weight,
                               const VogelPeukertMaterial& material) {
  // Form A is linear in f_Mat: evaluated once at f_Mat = 1.
  const SummaryRate unit =
      vogel_peukert_summary_rate(summary, x_m, weight, {1.0, material.x_w_min_J_m_per_kg}, RateForm::kA);
  FormARate r;
  r.rate_per_s = material.f_mat_kg_per_J_m * unit.rate_per_s;
  r.d_rate_d_f_mat = unit.rate_per_s;
  r.d_rate_d_x_w_min = -material.f_mat_kg_per_J_m * weight * unit.impacts_above;
  return r;
}

ClassRate vogel_peukert_rate(const ClassImpacts& in, const VogelPeukertMaterial& material, const RateOptions& options) {
  ClassRate r;
  r.upper_m = in.upper_m;
  r.lower_m = in.lower_m;
  r.representative_m = in.representative_m;
  r.particles = in.particles;
  if (in.particles <= 0 || in.window_s <= 0.0) return r;
  const double exposure = static_cast<double>(in.particles) * in.window_s;  // N_i T
  VogelPeukertMaterial used = material;
  if (!options.threshold) used.x_w_min_J_m_per_kg = 0.0;
  if (in.summary != nullptr && in.energy_J_per_kg.empty()) {
    const SummaryRate s = vogel_peukert_summary_rate(*in.summary, in.summary_x_m, 1.0 / exposure, used, options.form);
    r.collision_freq_per_s = s.impacts / exposure;
    r.above_threshold_freq_per_s = s.impacts_above / exposure;
    r.rate_per_s = s.rate_per_s;
    r.rate_error_bound_per_s = s.error_bound_per_s;
    r.share_impacts_above = s.impacts > 0.0 ? s.impacts_above / s.impacts : 0.0;
    r.share_energy_above = s.energy_total_J_per_kg > 0.0 ? s.energy_above_J_per_kg / s.energy_total_J_per_kg : 0.0;
    return r;
  }
  const double xwmin = used.x_w_min_J_m_per_kg;
  double sum_b = 0.0, energy_total = 0.0, energy_above = 0.0;
  std::size_t above = 0;
  for (std::size_t k = 0; k < in.energy_J_per_kg.size(); ++k) {
    const double e = in.energy_J_per_kg[k];
    const double x = in.diameter_m[k];
    const double excess = x * e - xwmin;  // the form of vogel_peukert_form_a, so both count the same impacts
    energy_total += e;
    if (excess > 0.0) {
      ++above;
      energy_above += e;
      if (options.form == RateForm::kB) sum_b += vogel_peukert_probability_of_excess(material.f_mat_kg_per_J_m, excess);
    }
  }
  const std::size_t n = in.energy_J_per_kg.size();
  r.collision_freq_per_s = static_cast<double>(n) / exposure;
  r.above_threshold_freq_per_s = static_cast<double>(above) / exposure;
  // nu_i <g>_i = (n / N T) (sum / n) = sum / (N T).
  r.rate_per_s = options.form == RateForm::kA
                     ? vogel_peukert_form_a(in.energy_J_per_kg, in.diameter_m, in.representative_m, 1.0 / exposure, used)
                           .rate_per_s
                     : sum_b / exposure;
  r.share_impacts_above = n > 0 ? static_cast<double>(above) / static_cast<double>(n) : 0.0;
  r.share_energy_above = energy_total > 0.0 ? energy_above / energy_total : 0.0;
  return r;
}

void require_energy(const dem::Spectra& spectra, ImpactEnergy energy) {
  if (energy == ImpactEnergy::kWork && !spectra.has_contact_work)
    throw InputError(fmt::format("{}: the spectra have no contact work (imported from an impact table without "
                                 "contact_work_J_per_kg); use the onset energy (--energy onset)",
                                 spectra.mill_file));
}

const dem::EnergySummary& class_summary(const dem::Spectra& spectra, const dem::ClassSpectrum& c, ImpactEnergy energy) {
  require_energy(spectra, energy);
  return energy == ImpactEnergy::kWork ? c.work_summary : c.onset_summary;
}

namespace {

// A class of the spectra as the rate formula sees it, before its energies (raw or summary) are set.
ClassImpacts class_without_energies(const dem::Spectra& spectra, const dem::ClassSpectrum& c) {
  ClassImpacts in;
  in.upper_m = c.upper_m;
  in.lower_m = c.lower_m;
  in.representative_m = c.representative_m;
  in.particles = c.particles;
  in.window_s = spectra.window_s;
  return in;
}

}  // namespace

std::vector<ClassRate> vogel_peukert_rates_from_summary(const dem::Spectra& spectra,
                                                        const VogelPeukertMaterial& material,
                                                        const RateOptions& options) {
  std::vector<ClassRate> out;
  for (const auto& c : spectra.classes) {
    ClassImpacts in = class_without_energies(spectra, c);
    in.summary = &class_summary(spectra, c, options.energy).by_x_energy;
    out.push_back(vogel_peukert_rate(in, material, options));
  }
  return out;
}

std::vector<ClassRate> vogel_peukert_rates(const dem::Spectra& spectra, const VogelPeukertMaterial& material,
                                           const RateOptions& options) {
  require_energy(spectra, options.energy);
  bool raw = true;
  for (const auto& c : spectra.classes) raw = raw && c.raw_energies;
  if (!raw) return vogel_peukert_rates_from_summary(spectra, material, options);
  std::vector<ClassRate> out;
  for (const auto& c : spectra.classes) {
    ClassImpacts in = class_without_energies(spectra, c);
    in.energy_J_per_kg = options.energy == ImpactEnergy::kWork ? std::span<const double>(c.contact_work_J_per_kg)
                                                               : std::span<const double>(c.onset_J_per_kg);
    in.diameter_m = c.diameter_m;
    out.push_back(vogel_peukert_rate(in, material, options));
  }
  return out;
}

double exponential_spectrum_rate_A_per_s(double x_m, double f_mat, double w_min, double theta, double nu) {
  return f_mat * x_m * nu * theta * std::exp(-w_min / theta);
}

double exponential_spectrum_rate_B_per_s(double x_m, double f_mat, double w_min, double theta, double nu) {
  const double a = f_mat * x_m * theta;
  return nu * std::exp(-w_min / theta) * a / (1.0 + a);
}

void write_rates_csv(const std::vector<ClassRate>& rates, const std::string& path) {
  {
    std::ofstream os(path, std::ios::trunc);
    if (!os) throw std::runtime_error("cannot write " + path);
    // Sizes in µm, the DEM's own time axis in seconds (docs/science.md, "Units in files"); each
    // number the shortest text that reads back exactly (src/common/csv_number.h).
    os << "class,upper_um,lower_um,representative_um,particles,collision_freq_per_s,above_threshold_freq_per_s,"
          "rate_per_s\n";
    for (std::size_t i = 0; i < rates.size(); ++i) {
      const auto& r = rates[i];
      os << fmt::format("{},{},{},{},{},{},{},{}\n", i + 1, csv_number_um(r.upper_m), csv_number_um(r.lower_m),
                        csv_number_um(r.representative_m), r.particles, csv_number(r.collision_freq_per_s),
                        csv_number(r.above_threshold_freq_per_s), csv_number(r.rate_per_s));
    }
    if (!os) throw std::runtime_error("error writing " + path);
  }
}

}  // namespace millpbm
