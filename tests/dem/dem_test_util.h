// Small builders for DEM tests: a one- or two-material configuration without a charge, and a
// single-particle initial state, and the tiny lab mill of the tests that run whole mills.
#pragma once

#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "dem/mill_config.h"
#include "dem/simulation.h"

namespace millpbm::dem::testing {

// The lab mill (datasets/mills/lab_mill.toml) shrunk to a mill that runs in a second: 40 balls,
// 60 feed particles in two classes (1.4 and 1 mm), the given schedule, `before_run` (tables such
// as [spectra]) before [run] and `run_lines` at the end of [run]. Throws std::logic_error if the
// lab mill no longer reads as this expects.
inline std::string tiny_lab_mill_text(const std::string& source_dir, double settle_s, double record_s,
                                      const std::string& before_run = "", const std::string& run_lines = "") {
  std::ifstream is(source_dir + "/datasets/mills/lab_mill.toml");
  std::string text((std::istreambuf_iterator<char>(is)), {});
  auto sub = [&](const std::string& from, const std::string& to) {
    const auto pos = text.find(from);
    if (pos == std::string::npos) throw std::logic_error("lab_mill.toml has no '" + from + "'");
    text.replace(pos, from.size(), to);
  };
  sub("count = 625", "count = 40");
  sub("diameter_m = [0.001]\nmass_fraction = [1.0]\ncount = 500",
      "diameter_m = [0.0014, 0.001]\nmass_fraction = [0.5, 0.5]\ncount = 60");
  sub("settle_s = 0.5", "settle_s = " + std::to_string(settle_s));
  sub("record_s = 1.0", "record_s = " + std::to_string(record_s) + (run_lines.empty() ? "" : "\n" + run_lines));
  if (!before_run.empty()) sub("[run]", before_run + "[run]");
  return text;
}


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
