#include "dem/timestep.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "dem/contact_model.h"
#include "src/common/input_error.h"

namespace millpbm::dem {

std::string TimeStepLimit::describe() const {
  return fmt::format(
      "stable dt {:.4g} s = min(t_c/{:.0f} = {:.4g} s [Hertz contact time {:.4g} s of {} at {:.3g} m/s], "
      "{:.1f} t_R = {:.4g} s [Rayleigh time {:.4g} s of {}])",
      stable_dt_s, kContactResolution, min_contact_time_s / kContactResolution, min_contact_time_s, contact_pair,
      impact_speed_m_per_s, kRayleighFraction, kRayleighFraction * min_rayleigh_time_s, min_rayleigh_time_s,
      rayleigh_particle);
}

double expected_max_impact_speed_m_per_s(const MillConfig& cfg) {
  if (cfg.run.max_impact_speed_m_per_s > 0.0) return cfg.run.max_impact_speed_m_per_s;
  const double shell = 2.0 * std::numbers::pi * cfg.drum.speed_rev_per_s * 0.5 * cfg.drum.diameter_m;
  const double fall = std::sqrt(2.0 * std::max(cfg.gravity_m_s2, 9.81) * cfg.drum.diameter_m);
  return shell + fall;
}

TimeStepLimit time_step_limit(const MillConfig& cfg) {
  struct Kind {
    std::string name;
    double radius_m, mass_kg;
    int material;
  };
  std::vector<Kind> kinds;
  auto add = [&](const std::string& what, double d, int mat) {
    const double m = cfg.materials[mat].density_kg_m3 * std::numbers::pi / 6.0 * d * d * d;
    kinds.push_back({fmt::format("{} {:.3g} mm", what, d * 1e3), 0.5 * d, m, mat});
  };
  if (cfg.balls.count > 0) add("ball", cfg.balls.diameter_m, cfg.ball_material);
  for (const auto& c : cfg.feed) add("feed", c.diameter_m, cfg.feed_material);
  // With breakage the smallest particle that can exist is a fragment of min_diameter_m.
  if (cfg.breakage.enabled) add("fragment", cfg.breakage.min_diameter_m, cfg.feed_material);
  TimeStepLimit lim;
  lim.impact_speed_m_per_s = expected_max_impact_speed_m_per_s(cfg);
  lim.min_contact_time_s = INFINITY;
  lim.min_rayleigh_time_s = INFINITY;
  const auto& wall = cfg.materials[cfg.drum.material];
  for (std::size_t a = 0; a < kinds.size(); ++a) {
    const auto& ma = cfg.materials[kinds[a].material];
    // Rayleigh time of a sphere: pi R sqrt(rho/G) / (0.1631 nu + 0.8766).
    const double g = ma.youngs_modulus_Pa / (2.0 * (1.0 + ma.poisson_ratio));
    const double tr =
        std::numbers::pi * kinds[a].radius_m * std::sqrt(ma.density_kg_m3 / g) / (0.1631 * ma.poisson_ratio + 0.8766);
    if (tr < lim.min_rayleigh_time_s) {
      lim.min_rayleigh_time_s = tr;
      lim.rayleigh_particle = kinds[a].name;
    }
    auto consider = [&](const std::string& name, double rstar, double mstar, double ystar) {
      const double tc = hertz_contact_time_s(mstar, rstar, ystar, lim.impact_speed_m_per_s);
      if (tc < lim.min_contact_time_s) {
        lim.min_contact_time_s = tc;
        lim.contact_pair = name;
      }
    };
    const double yw = 1.0 / ((1.0 - ma.poisson_ratio * ma.poisson_ratio) / ma.youngs_modulus_Pa +
                             (1.0 - wall.poisson_ratio * wall.poisson_ratio) / wall.youngs_modulus_Pa);
    consider(kinds[a].name + " - wall", kinds[a].radius_m, kinds[a].mass_kg, yw);
    for (std::size_t b = a; b < kinds.size(); ++b) {
      const auto& mb = cfg.materials[kinds[b].material];
      const double ys = 1.0 / ((1.0 - ma.poisson_ratio * ma.poisson_ratio) / ma.youngs_modulus_Pa +
                               (1.0 - mb.poisson_ratio * mb.poisson_ratio) / mb.youngs_modulus_Pa);
      const double rs = kinds[a].radius_m * kinds[b].radius_m / (kinds[a].radius_m + kinds[b].radius_m);
      const double ms = kinds[a].mass_kg * kinds[b].mass_kg / (kinds[a].mass_kg + kinds[b].mass_kg);
      consider(kinds[a].name + " - " + kinds[b].name, rs, ms, ys);
    }
  }
  lim.stable_dt_s = std::min(lim.min_contact_time_s / kContactResolution, kRayleighFraction * lim.min_rayleigh_time_s);
  return lim;
}

double choose_time_step_s(const MillConfig& cfg, const TimeStepLimit& limit) {
  if (!cfg.run.dt_s) return limit.stable_dt_s;
  if (*cfg.run.dt_s > limit.stable_dt_s)
    throw InputError(fmt::format("{}: key 'run.dt_s': dt {:.4g} s is above the {}; use dt_s <= {:.4g} or \"auto\"",
                                 cfg.source_path, *cfg.run.dt_s, limit.describe(), limit.stable_dt_s));
  return *cfg.run.dt_s;
}

}  // namespace millpbm::dem
