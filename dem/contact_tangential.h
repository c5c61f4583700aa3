// Tangential sub-model of the contact law: the Mindlin history spring with Coulomb sliding
// (docs/science.md §7; LIGGGHTS tangential_model_history). Stiffness S_t = 8 G* a on the accumulated
// tangential displacement, which is kept in the current tangent plane with its length preserved
// (the contact frame rotates); damped with the restitution damping while it sticks; capped at
// μ max(F_n, 0), and then (gross sliding) cut back to the cap and undamped.
#pragma once

#include <algorithm>
#include <cmath>

#include "dem/contact_damping.h"
#include "dem/contact_geometry.h"

namespace millpbm::dem {

struct HistoryTangential {
  double shear_star_Pa = 0.0;  // G*: 1/G* = 2(2 − ν_i)(1 + ν_i)/Y_i + 2(2 − ν_j)(1 + ν_j)/Y_j
  double friction = 0.0;       // Coulomb μ

  struct Result {
    double fx, fy, fz;  // tangential force on i [N]
  };

  static HistoryTangential from_materials(double youngs_i_Pa, double poisson_i, double youngs_j_Pa, double poisson_j,
                                          double friction) {
    return {1.0 / (2.0 * (2.0 - poisson_i) * (1.0 + poisson_i) / youngs_i_Pa +
                   2.0 * (2.0 - poisson_j) * (1.0 + poisson_j) / youngs_j_Pa),
            friction};
  }

  // One step: updates the spring `shear` (3 values, the contact's history) with the tangential
  // relative velocity over dt_s and returns the force. `normal_N` is the signed normal force.
  Result calculate(const ContactGeometry& g, double normal_speed_m_per_s, double contact_radius_m, double normal_N,
                   const RestitutionDamping& damping, double dt_s, double* shear) const {
    const double nx = g.nx, ny = g.ny, nz = g.nz, vn = normal_speed_m_per_s;
    double& sx = shear[0];
    double& sy = shear[1];
    double& sz = shear[2];
    const double vtx = g.vx - vn * nx, vty = g.vy - vn * ny, vtz = g.vz - vn * nz;
    // Keep the spring in the current tangent plane, preserving its length.
    const double s_old2 = sx * sx + sy * sy + sz * sz;
    if (s_old2 > 0.0) {
      const double sdn = sx * nx + sy * ny + sz * nz;
      sx -= sdn * nx;
      sy -= sdn * ny;
      sz -= sdn * nz;
      const double s_new2 = sx * sx + sy * sy + sz * sz;
      if (s_new2 > 0.0) {
        const double scale = std::sqrt(s_old2 / s_new2);
        sx *= scale;
        sy *= scale;
        sz *= scale;
      }
    }
    sx += vtx * dt_s;
    sy += vty * dt_s;
    sz += vtz * dt_s;
    const double kt = 8.0 * shear_star_Pa * contact_radius_m;
    double ftx = -kt * sx, fty = -kt * sy, ftz = -kt * sz;
    const double ft_spring = std::sqrt(ftx * ftx + fty * fty + ftz * ftz);
    // Coulomb limit on the compressive normal force only: near the end of a damped contact the
    // normal force turns slightly attractive, and friction under tension would be unphysical.
    const double ft_max = friction * std::max(normal_N, 0.0);
    if (ft_spring > ft_max) {
      // Gross sliding: the spring is cut back to the Coulomb limit and carries no damping.
      if (ft_spring > 0.0) {
        const double ratio = ft_max / ft_spring;
        ftx *= ratio;
        fty *= ratio;
        ftz *= ratio;
        sx = -ftx / kt;
        sy = -fty / kt;
        sz = -ftz / kt;
      }
    } else {
      const double gamma_t = damping.coefficient(kt, g.reduced_mass_kg);
      ftx -= gamma_t * vtx;
      fty -= gamma_t * vty;
      ftz -= gamma_t * vtz;
    }
    return {ftx, fty, ftz};
  }
};

}  // namespace millpbm::dem
