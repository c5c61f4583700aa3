#include "dem/spectra_recording.h"

#include <algorithm>
#include <cmath>

#include "dem/simulation.h"

namespace millpbm::dem {

void feed_class_edges(const std::vector<SizeClass>& feed, std::vector<double>& upper_m, std::vector<double>& lower_m) {
  const std::size_t n = feed.size();
  upper_m.assign(n, 0.0);
  lower_m.assign(n, 0.0);
  if (n > 0 && feed[0].upper_m > 0.0) {  // explicit edges ([feed] class_edges_m)
    for (std::size_t i = 0; i < n; ++i) {
      upper_m[i] = feed[i].upper_m;
      lower_m[i] = feed[i].lower_m;
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double d = feed[i].diameter_m;
    upper_m[i] = i == 0 ? (n > 1 ? d * std::sqrt(d / feed[1].diameter_m) : d * std::sqrt(2.0))
                        : std::sqrt(d * feed[i - 1].diameter_m);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double d = feed[i].diameter_m;
    lower_m[i] = i + 1 < n ? upper_m[i + 1] : (n > 1 ? d / std::sqrt(feed[n - 2].diameter_m / d) : d / std::sqrt(2.0));
  }
}

Spectra build_spectra(const Simulation& sim, const MillConfig& cfg, double mechanical_energy_change_J) {
  RecordedWindow w;
  w.window_s = sim.window_s();
  w.dt_s = sim.dt_s();
  w.particles = static_cast<std::int64_t>(sim.size());
  for (std::size_t i = 0; i < sim.size(); ++i) {
    if (!sim.is_feed(i)) continue;
    w.feed_size_class.push_back(sim.size_class(i));
    w.feed_diameter_m.push_back(2.0 * sim.radius_m(i));
  }
  w.impacts = &sim.impacts();
  w.drum_work_J = sim.drum_work_J();
  w.dissipated_J = sim.dissipated_J();
  w.mechanical_energy_change_J = mechanical_energy_change_J;
  w.drum_speed_rad_per_s = sim.drum_omega_rad_per_s();
  return build_spectra(w, cfg);
}

Spectra build_spectra(const RecordedWindow& w, const MillConfig& cfg) {
  Spectra s;
  s.mill_file = cfg.source_path;
  s.onset_convention = cfg.spectra.onset_convention;
  s.engine = w.engine;
  s.window_s = w.window_s;
  s.dt_s = w.dt_s;
  s.steps = static_cast<std::int64_t>(std::llround(s.window_s / s.dt_s));
  s.particles = w.particles;
  s.feed_particles = static_cast<std::int64_t>(w.feed_size_class.size());
  s.balls = s.particles - s.feed_particles;
  s.drum_work_J = w.drum_work_J;
  s.dissipated_J = w.dissipated_J;
  s.mechanical_energy_change_J = w.mechanical_energy_change_J;
  s.drum_speed_rad_per_s = w.drum_speed_rad_per_s;
  const auto& so = cfg.spectra;
  const double decades = std::log10(so.energy_max_J_per_kg / so.energy_min_J_per_kg);
  const int nb = std::max(1, static_cast<int>(std::lround(decades * so.bins_per_decade)));
  const double lmin = std::log10(so.energy_min_J_per_kg), lstep = decades / nb;
  for (int b = 0; b <= nb; ++b) s.bin_edges_J_per_kg.push_back(std::pow(10.0, lmin + lstep * b));
  std::vector<double> upper, lower;
  feed_class_edges(cfg.feed, upper, lower);
  s.classes.resize(cfg.feed.size());
  for (std::size_t c = 0; c < cfg.feed.size(); ++c) {
    auto& cs = s.classes[c];
    cs.upper_m = upper[c];
    cs.lower_m = lower[c];
    cs.onset_histogram.assign(static_cast<std::size_t>(kPartnerTypes) * static_cast<std::size_t>(nb), 0);
    cs.work_histogram.assign(static_cast<std::size_t>(kPartnerTypes) * static_cast<std::size_t>(nb), 0);
  }
  std::vector<double> dsum(cfg.feed.size(), 0.0);
  for (std::size_t k = 0; k < w.feed_size_class.size(); ++k) {
    const auto c = static_cast<std::size_t>(w.feed_size_class[k]);
    ++s.classes[c].particles;
    dsum[c] += w.feed_diameter_m[k];
  }
  for (std::size_t c = 0; c < s.classes.size(); ++c)
    s.classes[c].representative_m =
        s.classes[c].particles > 0 ? dsum[c] / static_cast<double>(s.classes[c].particles) : cfg.feed[c].diameter_m;
  auto bin_of = [&](double e) { return static_cast<int>(std::floor((std::log10(e) - lmin) / lstep)); };
  auto add = [&](std::vector<std::int64_t>& h, std::array<std::int64_t, kPartnerTypes>& under,
                 std::array<std::int64_t, kPartnerTypes>& over, int partner, double e) {
    const int b = e > 0.0 ? bin_of(e) : -1;
    if (b < 0)
      ++under[partner];
    else if (b >= nb)
      ++over[partner];
    else
      ++h[static_cast<std::size_t>(partner) * static_cast<std::size_t>(nb) + static_cast<std::size_t>(b)];
  };
  for (const Impact& im : *w.impacts) {
    auto& cs = s.classes[static_cast<std::size_t>(im.size_class)];
    const int pt = static_cast<std::uint8_t>(im.partner_type);  // 0..2 (PartnerType)
    const double onset = s.onset_convention == "pfm"     ? im.onset_pfm_J_per_kg
                         : s.onset_convention == "musen" ? im.onset_musen_J_per_kg
                                                         : im.onset_J_per_kg;
    ++cs.impacts[pt];
    cs.onset_J_per_kg.push_back(onset);
    cs.contact_work_J_per_kg.push_back(im.contact_work_J_per_kg);
    cs.diameter_m.push_back(im.diameter_m);
    cs.partner_type.push_back(im.partner_type);
    cs.complete.push_back(im.complete);
    add(cs.onset_histogram, cs.onset_underflow, cs.onset_overflow, pt, onset);
    add(cs.work_histogram, cs.work_underflow, cs.work_overflow, pt, im.contact_work_J_per_kg);
  }
  if (so.raw_impacts) s.raw_impacts = *w.impacts;
  return s;
}

}  // namespace millpbm::dem
