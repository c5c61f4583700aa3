// Rolling sub-model of the contact law: constant-torque rolling resistance (LIGGGHTS
// rolling_friction epsd2; Ai et al. 2011, model A): |M| = μ_r R* F_n,el, opposing the relative
// spin ω_i − ω_j (for a wall the drum's spin, so that a ball carried by the shell is not braked).
#pragma once

#include <cmath>

#include "dem/contact_geometry.h"

namespace millpbm::dem {

struct ConstantTorqueRolling {
  double rolling_friction = 0.0;  // dimensionless μ_r; 0 = no rolling resistance

  struct Result {
    double mx, my, mz;  // torque on i [N m]
  };

  Result calculate(const ContactGeometry& g, double elastic_normal_N) const {
    if (rolling_friction > 0.0) {
      const double w2 = g.wx * g.wx + g.wy * g.wy + g.wz * g.wz;
      if (w2 > 0.0) {
        const double m = rolling_friction * g.reduced_radius_m * elastic_normal_N / std::sqrt(w2);
        return {-m * g.wx, -m * g.wy, -m * g.wz};
      }
    }
    return {0.0, 0.0, 0.0};
  }
};

}  // namespace millpbm::dem
