#include "dem/spectra_recording.h"

#include <cmath>

#include "dem/simulation.h"

namespace millpbm::dem {

Spectra build_spectra(const Simulation& sim, const MillConfig& cfg, double mechanical_energy_change_J,
                      const SpectraAccumulator* streamed) {
  SpectraAccumulator acc = streamed != nullptr ? *streamed : SpectraAccumulator(cfg, cfg.spectra.raw_impacts);
  for (const Impact& im : sim.impacts()) acc.add(im);
  Spectra s = std::move(acc.spectra());
  s.window_s = sim.window_s();
  s.dt_s = sim.dt_s();
  s.steps = static_cast<std::int64_t>(std::llround(s.window_s / s.dt_s));
  s.particles = static_cast<std::int64_t>(sim.size());
  s.feed_particles = static_cast<std::int64_t>(sim.feed_count());
  s.balls = s.particles - s.feed_particles;
  s.drum_work_J = sim.drum_work_J();
  s.dissipated_J = sim.dissipated_J();
  s.mechanical_energy_change_J = mechanical_energy_change_J;
  s.drum_speed_rad_per_s = sim.drum_omega_rad_per_s();
  std::vector<double> dsum(cfg.feed.size(), 0.0);
  std::vector<std::int64_t> count(cfg.feed.size(), 0);
  for (std::size_t i = 0; i < sim.size(); ++i) {
    if (!sim.is_feed(i)) continue;
    const auto c = static_cast<std::size_t>(sim.size_class(i));
    ++count[c];
    dsum[c] += 2.0 * sim.radius_m(i);
  }
  for (std::size_t c = 0; c < s.classes.size(); ++c) {
    s.classes[c].particles = count[c];
    s.classes[c].representative_m =
        count[c] > 0 ? dsum[c] / static_cast<double>(count[c]) : cfg.feed[c].diameter_m;
  }
  if (cfg.spectra.raw_impacts) s.raw_impacts = sim.impacts();
  return s;
}

}  // namespace millpbm::dem
