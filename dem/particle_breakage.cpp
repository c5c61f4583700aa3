#include "dem/particle_breakage.h"

#include "src/particle/ufrj_strength.h"
#include "src/particle/vogel_peukert.h"

#include <algorithm>
#include <cmath>

namespace millpbm::dem {

double breakage_probability(double f_mat_kg_per_J_m, double x_w_min_J_m_per_kg, double diameter_m,
                            double energy_J_per_kg) {
  return vogel_peukert_probability(f_mat_kg_per_J_m, x_w_min_J_m_per_kg, diameter_m, energy_J_per_kg);
}

std::vector<double> place_fragments(const std::vector<double>& radius_m, double parent_radius_m, BreakageRng& rng) {
  const std::size_t n = radius_m.size();
  std::vector<double> c(3 * n, 0.0);
  auto bound = [&](std::size_t k) { return std::max(0.0, parent_radius_m - radius_m[k]); };
  // Keeps centre k within R − r_k (the fragment inside the parent's volume).
  auto clamp_inside = [&](std::size_t k) {
    const double r2 = c[3 * k] * c[3 * k] + c[3 * k + 1] * c[3 * k + 1] + c[3 * k + 2] * c[3 * k + 2];
    const double b = bound(k);
    if (r2 > b * b) {
      const double s = b / std::sqrt(r2);
      for (int q = 0; q < 3; ++q) c[3 * k + q] *= s;
    }
  };
  for (std::size_t k = 0; k < n; ++k) {
    const double b = bound(k);
    // Uniform in the ball of radius b by rejection from its cube (accepts 52 % of the draws).
    for (;;) {
      double p[3];
      for (double& v : p) v = (2.0 * rng.uniform() - 1.0) * b;
      if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= b * b) {
        for (int q = 0; q < 3; ++q) c[3 * k + q] = p[q];
        break;
      }
    }
  }
  for (int sweep = 0; sweep < kFragmentPlacementSweeps; ++sweep)
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) {
        double d[3] = {c[3 * a] - c[3 * b], c[3 * a + 1] - c[3 * b + 1], c[3 * a + 2] - c[3 * b + 2]};
        double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        const double overlap = radius_m[a] + radius_m[b] - dist;
        if (overlap <= 0.0) continue;
        if (dist < 1e-300) {  // coincident centres: separate along x
          d[0] = 1.0;
          d[1] = d[2] = 0.0;
          dist = 1.0;
        }
        for (int q = 0; q < 3; ++q) {
          c[3 * a + q] += 0.5 * overlap * d[q] / dist;
          c[3 * b + q] -= 0.5 * overlap * d[q] / dist;
        }
        clamp_inside(a);
        clamp_inside(b);
      }
  return c;
}

BreakageState::BreakageState(const BreakageConfig& config, std::uint64_t seed, double feed_mass_kg)
    // A stream of its own, distinct from insertion's mt19937_64 on the same seed.
    : rng(seed ^ 0x6272656b61676521ULL), feed_kg(feed_mass_kg), config_(config),
      austin_{config.phi, config.gamma, config.beta} {}

bool BreakageState::decide(double diameter_m, double energy_J_per_kg) {
  const double p =
      breakage_probability(config_.f_mat_kg_per_J_m, config_.x_w_min_J_m_per_kg, diameter_m, energy_J_per_kg);
  if (p <= 0.0) return false;
  return rng.uniform() < p;
}

double BreakageState::draw_strength(double diameter_m) {
  if (!config_.is_ufrj()) return INFINITY;
  // u in (0, 1): the 53-bit uniform is in [0, 1); its midpoint offset keeps u away from 0.
  const double u = rng.uniform() + 0x1.0p-54;
  return ufrj_strength_at_J_per_kg(config_.ufrj, diameter_m, u);
}

std::size_t BreakageState::class_of(double diameter_m) const {
  const double d_um = diameter_m * 1e6;
  const std::vector<double>& e = config_.psd_upper_um;
  for (std::size_t c = 0; c + 1 < e.size(); ++c)
    if (d_um >= e[c + 1]) return c;
  return e.size() - 1;
}

std::vector<double> BreakageState::same_class_shares() const {
  std::vector<double> same(classes(), 0.0), broken(classes(), 0.0), share(classes(), NAN);
  for (const BreakageEvent& ev : events) {
    same[static_cast<std::size_t>(ev.parent_class)] += ev.same_class_kg;
    broken[static_cast<std::size_t>(ev.parent_class)] += ev.mass_kg;
  }
  for (std::size_t c = 0; c < classes(); ++c)
    if (broken[c] > 0.0) share[c] = same[c] / broken[c];
  return share;
}

void BreakageState::record_psd(double time_s, std::uint64_t window_steps, const std::vector<double>& diameters_m,
                               const std::vector<double>& masses_kg) {
  const std::size_t nc = classes();
  std::vector<double> row(nc, 0.0);
  double simulated = 0.0;
  for (std::size_t k = 0; k < diameters_m.size(); ++k) {
    row[class_of(diameters_m[k])] += masses_kg[k];
    simulated += masses_kg[k];
  }
  row[nc - 1] += pan_kg;
  psd_times_s.push_back(time_s);
  psd_window_steps.push_back(window_steps);
  psd_mass_kg.insert(psd_mass_kg.end(), row.begin(), row.end());
  psd_simulated_kg.push_back(simulated);
  psd_pan_kg.push_back(pan_kg);
}

}  // namespace millpbm::dem
