// Normal sub-model of the contact law: the Hertz spring (docs/science.md §7; LIGGGHTS
// normal_model_hertz). Contact radius a = sqrt(R* δ), normal stiffness S_n = dF/dδ = 2 Y* a,
// elastic force F_n,el = 4/3 Y* a δ = 2/3 S_n δ (Johnson 1985, eq. 4.22).
#pragma once

#include <cmath>

#include "dem/contact_geometry.h"

namespace millpbm::dem {

struct HertzNormal {
  // Y*: 1/Y* = (1 - ν_i²)/Y_i + (1 - ν_j²)/Y_j.
  double youngs_star_Pa = 0.0;

  struct Result {
    double contact_radius_m;   // a
    double stiffness_N_per_m;  // S_n, which the damping scales with
    double elastic_N;          // F_n,el > 0
  };

  static HertzNormal from_materials(double youngs_i_Pa, double poisson_i, double youngs_j_Pa, double poisson_j) {
    return {1.0 / ((1.0 - poisson_i * poisson_i) / youngs_i_Pa + (1.0 - poisson_j * poisson_j) / youngs_j_Pa)};
  }

  Result calculate(const ContactGeometry& g) const {
    const double a = std::sqrt(g.reduced_radius_m * g.overlap_m);
    const double sn = 2.0 * youngs_star_Pa * a;
    return {a, sn, (2.0 / 3.0) * sn * g.overlap_m};
  }
};

}  // namespace millpbm::dem
