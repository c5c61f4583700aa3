// Small builders for DEM tests: a one- or two-material configuration without a charge, and a
// single-particle initial state.
#pragma once

#include "dem/mill_config.h"
#include "dem/simulation.h"

namespace millpbm::dem::testing {

// Material 0 = the particles, material 1 = the wall (rigid unless a modulus is given). No
// gravity, a stationary drum of diameter `drum_diameter_m`, exact cylinder.
inline MillConfig two_material_config(double youngs_Pa, double poisson, double density, double restitution,
                                      double friction, double rolling = 0.0, double wall_youngs_Pa = 1e30,
                                      double wall_poisson = 0.0, double drum_diameter_m = 2.0,
                                      double drum_length_m = 1.0) {
  MillConfig c;
  c.source_path = "test";
  c.drum.diameter_m = drum_diameter_m;
  c.drum.length_m = drum_length_m;
  c.drum.speed_rev_per_s = 0.0;
  c.drum.facets = 0;
  c.drum.material = 1;
  c.materials = {{"sphere", density, youngs_Pa, poisson}, {"wall", density, wall_youngs_Pa, wall_poisson}};
  const Interaction in{restitution, friction, rolling};
  c.pair_table.assign(2, std::vector<Interaction>(2, in));
  c.pair_defined.assign(2, std::vector<bool>(2, true));
  c.gravity_m_s2 = 0.0;
  return c;
}

inline SizeClass size_class(double diameter_m, std::size_t count, double mass_fraction) {
  SizeClass c;
  c.diameter_m = diameter_m;
  c.count = count;
  c.mass_fraction = mass_fraction;
  return c;
}

inline ParticleInit feed_particle(double x, double y, double z, double vx, double vy, double vz, double diameter) {
  ParticleInit p;
  p.x_m = x;
  p.y_m = y;
  p.z_m = z;
  p.vx = vx;
  p.vy = vy;
  p.vz = vz;
  p.diameter_m = diameter;
  p.material = 0;
  p.feed = true;  // feed particles get impact records (duration, peak force)
  p.size_class = 0;
  return p;
}

}  // namespace millpbm::dem::testing
