#include "dem/insertion.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "src/common/input_error.h"

namespace millpbm::dem {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Portable uniform [0, 1) from a 64-bit engine (std::uniform_real_distribution is not specified
// bit-for-bit across standard libraries; insertion must not depend on that).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

std::vector<ParticleInit> insert_charge(const MillConfig& cfg) {
  std::mt19937_64 rng(cfg.run.seed);
  std::vector<ParticleInit> out;
  const double rdrum = 0.5 * cfg.drum.diameter_m;
  // Inner free radius: the facet planes lie inside the vertex circle, lifters take their height.
  double rfree = cfg.drum.facets > 0 ? rdrum * std::cos(std::numbers::pi / cfg.drum.facets) : rdrum;
  if (cfg.drum.lifters.count > 0) rfree = rdrum - cfg.drum.lifters.height_m;
  // Brute-force overlap test against a coarse grid would be faster, but insertion is done once and
  // takes milliseconds for thousands of particles.
  auto place = [&](double d_class, int material, bool feed, int cls, std::size_t count, const char* key,
                   const InsertionBox& box, const std::vector<double>& diameters) {
    for (std::size_t k = 0; k < count; ++k) {
      const double d = diameters.empty() ? d_class : diameters[k];
      const double r = 0.5 * d;
      bool placed = false;
      for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
        const double rho = (std::min(rfree, box.max_radius_m) - r - 1e-6) * std::sqrt(uniform01(rng));
        const double phi = kTwoPi * uniform01(rng);
        const double zz = r + 1e-6 + (cfg.drum.length_m - d - 2e-6) * uniform01(rng);
        const double xx = rho * std::cos(phi), yy = rho * std::sin(phi);
        // The whole sphere inside the insertion box.
        if (xx - r < box.lo_m[0] || xx + r > box.hi_m[0] || yy - r < box.lo_m[1] || yy + r > box.hi_m[1] ||
            zz - r < box.lo_m[2] || zz + r > box.hi_m[2])
          continue;
        bool ok = true;
        for (const auto& p : out) {
          const double dx = p.x_m - xx, dy = p.y_m - yy, dz = p.z_m - zz, rs = 0.5 * p.diameter_m + r;
          if (dx * dx + dy * dy + dz * dz < rs * rs) {
            ok = false;
            break;
          }
        }
        if (ok) {
          ParticleInit pi;
          pi.x_m = xx;
          pi.y_m = yy;
          pi.z_m = zz;
          pi.diameter_m = d;
          pi.material = material;
          pi.feed = feed;
          pi.size_class = cls;
          out.push_back(pi);
          placed = true;
        }
      }
      if (!placed)
        throw InputError(
            fmt::format("{}: key '{}': could not insert particle {} of {} (diameter {} m) without "
                        "overlap after 100000 attempts: the charge does not fit in the drum",
                        cfg.source_path, key, k + 1, count, d));
    }
  };
  if (cfg.balls.count > 0)
    place(cfg.balls.diameter_m, cfg.ball_material, false, -1, cfg.balls.count, "balls.count", cfg.ball_box, {});
  for (std::size_t c = 0; c < cfg.feed.size(); ++c)
    place(cfg.feed[c].diameter_m, cfg.feed_material, true, static_cast<int>(c), cfg.feed[c].count, "feed", cfg.feed_box,
          cfg.feed[c].particle_diameters_m);
  return out;
}

}  // namespace millpbm::dem
