#include "src/rates/vogel_peukert_rates.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "src/common/input_error.h"
#include "src/common/toml_reader.h"

namespace millpbm {

VogelPeukertMaterial load_vogel_peukert_material(const std::string& path) {
  const toml::table root = read_toml_file(path);
  TableReader t(&root, "", path);
  VogelPeukertMaterial m;
  m.f_mat_kg_per_J_m = t.positive("f_mat_kg_per_J_m");
  m.x_w_min_J_m_per_kg = t.non_negative("x_w_min_J_m_per_kg");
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
      if (options.form == RateForm::kB) sum_b += -std::expm1(-material.f_mat_kg_per_J_m * excess);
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

std::vector<ClassRate> vogel_peukert_rates(const dem::Spectra& spectra, const VogelPeukertMaterial& material,
                                           const RateOptions& options) {
  std::vector<ClassRate> out;
  for (const auto& c : spectra.classes) {
    ClassImpacts in;
    in.upper_m = c.upper_m;
    in.lower_m = c.lower_m;
    in.representative_m = c.representative_m;
    in.particles = c.particles;
    in.window_s = spectra.window_s;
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
    os << "class,upper_m,lower_m,representative_m,particles,collision_freq_per_s,above_threshold_freq_per_s,rate_per_"
          "s\n";
    for (std::size_t i = 0; i < rates.size(); ++i) {
      const auto& r = rates[i];
      os << fmt::format("{},{:.9g},{:.9g},{:.9g},{},{:.9g},{:.9g},{:.9g}\n", i + 1, r.upper_m, r.lower_m,
                        r.representative_m, r.particles, r.collision_freq_per_s, r.above_threshold_freq_per_s,
                        r.rate_per_s);
    }
    if (!os) throw std::runtime_error("error writing " + path);
  }
}

}  // namespace millpbm
