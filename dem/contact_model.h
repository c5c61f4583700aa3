// Hertz–Mindlin contact with tangential history, restitution-based viscous damping and
// constant-torque rolling resistance (SCIENCE.md §7; the LIGGGHTS `gran model hertz tangential
// history rolling_friction epsd2` model, so that the benchmark compares like with like).
//
// Contact end: the contact lasts while the overlap is positive and the normal force is NOT
// clamped at zero (a small attractive viscous force is allowed near the end). With this choice the
// damping coefficient below gives exactly the pair's restitution e at any impact speed.
#pragma once

#include <algorithm>
#include <cmath>

namespace millpbm::dem {

// Material-pair constants that do not depend on the two particles' sizes.
struct PairConstants {
  double youngs_star_Pa = 0.0;  // Y*: 1/Y* = (1 - nu_i^2)/Y_i + (1 - nu_j^2)/Y_j
  double shear_star_Pa = 0.0;   // G*: 1/G* = 2(2 - nu_i)(1 + nu_i)/Y_i + ...
  double damping_factor = 0.0;  // -2 sqrt(5/6) beta >= 0, beta = ln e / sqrt(ln^2 e + pi^2)
  double friction = 0.0;
  double rolling_friction = 0.0;
};

inline PairConstants make_pair_constants(double youngs_i_Pa, double poisson_i, double youngs_j_Pa, double poisson_j,
                                         double restitution, double friction, double rolling_friction) {
  PairConstants c;
  c.youngs_star_Pa = 1.0 / ((1.0 - poisson_i * poisson_i) / youngs_i_Pa + (1.0 - poisson_j * poisson_j) / youngs_j_Pa);
  c.shear_star_Pa = 1.0 / (2.0 * (2.0 - poisson_i) * (1.0 + poisson_i) / youngs_i_Pa +
                           2.0 * (2.0 - poisson_j) * (1.0 + poisson_j) / youngs_j_Pa);
  const double ln_e = std::log(restitution);
  const double beta = ln_e / std::sqrt(ln_e * ln_e + M_PI * M_PI);
  c.damping_factor = -2.0 * std::sqrt(5.0 / 6.0) * beta;
  c.friction = friction;
  c.rolling_friction = rolling_friction;
  return c;
}

// Hertz contact time of a head-on elastic impact at speed v (SCIENCE.md §7).
inline double hertz_contact_time_s(double reduced_mass_kg, double reduced_radius_m, double youngs_star_Pa,
                                   double speed_m_per_s) {
  return 2.868 * std::pow(reduced_mass_kg * reduced_mass_kg /
                              (reduced_radius_m * youngs_star_Pa * youngs_star_Pa * speed_m_per_s),
                          0.2);
}

// Peak force of a head-on elastic Hertz impact (Johnson 1985, eq. 11.24):
// delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5), F_max = 4/3 Y* sqrt(R*) delta_max^(3/2).
inline double hertz_peak_force_N(double reduced_mass_kg, double reduced_radius_m, double youngs_star_Pa,
                                 double speed_m_per_s) {
  const double dmax = std::pow(
      15.0 * reduced_mass_kg * speed_m_per_s * speed_m_per_s / (16.0 * youngs_star_Pa * std::sqrt(reduced_radius_m)),
      0.4);
  return 4.0 / 3.0 * youngs_star_Pa * std::sqrt(reduced_radius_m) * dmax * std::sqrt(dmax);
}

// Elastic energy stored in a Hertz normal contact: 8/15 Y* sqrt(R*) delta^(5/2).
inline double hertz_elastic_energy_J(double reduced_radius_m, double youngs_star_Pa, double overlap_m) {
  return 8.0 / 15.0 * youngs_star_Pa * std::sqrt(reduced_radius_m) * overlap_m * overlap_m * std::sqrt(overlap_m);
}

// Result of one contact evaluation. Force and rolling torque act on particle i (the partner gets
// the opposite); the tangential force's lever torques are applied by the caller.
struct ContactForce {
  double fx, fy, fz;        // total force on i (normal + tangential)
  double ftx, fty, ftz;     // tangential part
  double mx, my, mz;        // rolling-resistance torque on i
  double normal_N;          // signed normal force (elastic + damping), > 0 repulsive
  double elastic_normal_N;  // Hertz part only
};

// Evaluates the contact. n: unit normal from the partner to i; overlap_m > 0; v_rel: velocity of
// i's surface minus the partner's at the contact point; w_rel: angular velocity of i minus the
// partner's (rolling). shear: the tangential history (spring elongation), updated in place.
inline ContactForce hertz_mindlin(const PairConstants& c, double reduced_radius_m, double reduced_mass_kg, double nx,
                                  double ny, double nz, double overlap_m, double vx, double vy, double vz, double wx,
                                  double wy, double wz, double dt_s, double& sx, double& sy, double& sz) {
  ContactForce out;
  const double a = std::sqrt(reduced_radius_m * overlap_m);
  const double sn = 2.0 * c.youngs_star_Pa * a;
  const double fn_el = (2.0 / 3.0) * sn * overlap_m;  // 4/3 Y* a delta
  const double vn = vx * nx + vy * ny + vz * nz;
  const double gamma_n = c.damping_factor * std::sqrt(sn * reduced_mass_kg);
  const double fn = fn_el - gamma_n * vn;
  // Tangential relative velocity and the history spring (LIGGGHTS tangential_model_history).
  const double vtx = vx - vn * nx, vty = vy - vn * ny, vtz = vz - vn * nz;
  // Keep the spring in the current tangent plane, preserving its length (the contact frame rotates).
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
  const double kt = 8.0 * c.shear_star_Pa * a;
  double ftx = -kt * sx, fty = -kt * sy, ftz = -kt * sz;
  const double ft_spring = std::sqrt(ftx * ftx + fty * fty + ftz * ftz);
  // Coulomb limit on the compressive normal force only: near the end of a damped contact the
  // normal force turns slightly attractive, and friction under tension would be unphysical.
  const double ft_max = c.friction * std::max(fn, 0.0);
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
    const double gamma_t = c.damping_factor * std::sqrt(kt * reduced_mass_kg);
    ftx -= gamma_t * vtx;
    fty -= gamma_t * vty;
    ftz -= gamma_t * vtz;
  }
  out.ftx = ftx;
  out.fty = fty;
  out.ftz = ftz;
  out.fx = fn * nx + ftx;
  out.fy = fn * ny + fty;
  out.fz = fn * nz + ftz;
  out.normal_N = fn;
  out.elastic_normal_N = fn_el;
  // Constant-torque rolling resistance (LIGGGHTS epsd2): |M| = mu_r R* F_n,el against w_rel.
  out.mx = out.my = out.mz = 0.0;
  if (c.rolling_friction > 0.0) {
    const double w2 = wx * wx + wy * wy + wz * wz;
    if (w2 > 0.0) {
      const double m = c.rolling_friction * reduced_radius_m * fn_el / std::sqrt(w2);
      out.mx = -m * wx;
      out.my = -m * wy;
      out.mz = -m * wz;
    }
  }
  return out;
}

}  // namespace millpbm::dem
