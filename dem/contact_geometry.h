// What a contact law needs to know about one contact at one step, for a particle pair and a wall
// contact alike (the wall is a partner of infinite mass and radius).
#pragma once

namespace millpbm::dem {

struct ContactGeometry {
  double nx, ny, nz;        // unit normal from the partner to i
  double overlap_m;         // δ > 0
  double reduced_radius_m;  // R* = R_i R_j / (R_i + R_j); R_i for a wall
  double reduced_mass_kg;   // m* = m_i m_j / (m_i + m_j); m_i for a wall
  double vx, vy, vz;        // velocity of i's surface minus the partner's at the contact point [m/s]
  double wx, wy, wz;        // angular velocity of i minus the partner's [rad/s] (rolling)

  // Normal component of the relative velocity (< 0 while approaching).
  double normal_speed_m_per_s() const { return vx * nx + vy * ny + vz * nz; }
};

}  // namespace millpbm::dem
