// The contact law: Hertz–Mindlin with tangential history, restitution-based viscous damping and
// constant-torque rolling resistance (docs/science.md §7; the LIGGGHTS `gran model hertz tangential
// history rolling_friction epsd2` model, so that the benchmark compares like with like), composed
// as LIGGGHTS GRANULAR does from one sub-model per effect, each with its parameters and
// references in its own header:
//   normal      dem/contact_normal.h      HertzNormal            F_n,el = 4/3 Y* a δ
//   damping     dem/contact_damping.h     RestitutionDamping     γ = −2 √(5/6) β √(S m*)
//   tangential  dem/contact_tangential.h  HistoryTangential      S_t = 8 G* a, Coulomb cap
//   rolling     dem/contact_rolling.h     ConstantTorqueRolling  |M| = μ_r R* F_n,el
// on a ContactGeometry (dem/contact_geometry.h). The parts are plain structs called inline, so the
// composition costs nothing in the force loops.
//
// Contact end: the contact lasts while the overlap is positive and the normal force is NOT
// clamped at zero (a small attractive viscous force is allowed near the end). With this choice the
// damping gives exactly the pair's restitution e at any impact speed.
#pragma once

#include <algorithm>
#include <cmath>

#include "dem/contact_damping.h"
#include "dem/contact_geometry.h"
#include "dem/contact_normal.h"
#include "dem/contact_rolling.h"
#include "dem/contact_tangential.h"

namespace millpbm::dem {

// The sub-models' parameters for one material pair (they do not depend on the particles' sizes).
struct PairConstants {
  HertzNormal normal;
  RestitutionDamping damping;
  HistoryTangential tangential;
  ConstantTorqueRolling rolling;
};

inline PairConstants make_pair_constants(double youngs_i_Pa, double poisson_i, double youngs_j_Pa, double poisson_j,
                                         double restitution, double friction, double rolling_friction) {
  return {HertzNormal::from_materials(youngs_i_Pa, poisson_i, youngs_j_Pa, poisson_j),
          RestitutionDamping::from_restitution(restitution),
          HistoryTangential::from_materials(youngs_i_Pa, poisson_i, youngs_j_Pa, poisson_j, friction),
          ConstantTorqueRolling{rolling_friction}};
}

// Hertz contact time of a head-on elastic impact at speed v (docs/science.md §7).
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

// Evaluates the contact at one step: the normal spring and its damping, then the tangential
// spring (capped by the signed normal force), then the rolling torque. `shear` is the contact's
// tangential history (3 values), updated in place.
inline ContactForce hertz_mindlin(const PairConstants& c, const ContactGeometry& g, double dt_s, double* shear) {
  const HertzNormal::Result normal = c.normal.calculate(g);
  const double vn = g.normal_speed_m_per_s();
  const double fn = normal.elastic_N - c.damping.coefficient(normal.stiffness_N_per_m, g.reduced_mass_kg) * vn;
  const HistoryTangential::Result t =
      c.tangential.calculate(g, vn, normal.contact_radius_m, fn, c.damping, dt_s, shear);
  const ConstantTorqueRolling::Result m = c.rolling.calculate(g, normal.elastic_N);
  ContactForce out;
  out.ftx = t.fx;
  out.fty = t.fy;
  out.ftz = t.fz;
  out.fx = fn * g.nx + t.fx;
  out.fy = fn * g.ny + t.fy;
  out.fz = fn * g.nz + t.fz;
  out.normal_N = fn;
  out.elastic_normal_N = normal.elastic_N;
  out.mx = m.mx;
  out.my = m.my;
  out.mz = m.mz;
  return out;
}

}  // namespace millpbm::dem
