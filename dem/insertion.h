// Insertion of the charge: random sequential placement of the balls and the feed inside the drum,
// non-overlapping and at rest. Done once per run, before the engine exists.
#pragma once

#include <vector>

#include "dem/mill_config.h"

namespace millpbm::dem {

// Initial state of one particle.
struct ParticleInit {
  double x_m = 0, y_m = 0, z_m = 0;
  double vx = 0, vy = 0, vz = 0;  // m/s
  double wx = 0, wy = 0, wz = 0;  // rad/s
  double diameter_m = 0;
  int material = 0;
  bool feed = false;
  int size_class = -1;  // feed class (0-based, coarsest first); -1 for balls
};

// Random non-overlapping insertion of the configured charge into the drum: balls first, then the
// feed classes coarsest first, each inside its optional insertion box. Deterministic for
// cfg.run.seed on every standard library. Throws InputError (key balls.count / feed) if they do
// not fit.
std::vector<ParticleInit> insert_charge(const MillConfig& cfg);

}  // namespace millpbm::dem
