// One impact on a feed particle (docs/science.md §5): created at the first step of a new contact,
// completed at contact end. A feed–feed contact gives one record per feed particle.
#pragma once

#include <cstdint>

namespace millpbm::dem {

enum class PartnerType : std::int8_t { kBall = 0, kWall = 1, kFeed = 2 };
inline constexpr int kPartnerTypes = 3;
inline const char* partner_name(int t) { return t == 0 ? "ball" : t == 1 ? "wall" : "feed"; }

// Partner ids for walls (particle ids are >= 0).
inline constexpr std::int32_t kWallCylinder = -1;  // shell (exact or faceted)
inline constexpr std::int32_t kWallCapLow = -2;    // end wall z = 0
inline constexpr std::int32_t kWallCapHigh = -3;   // end wall z = L
inline constexpr std::int32_t kWallLifter = -4;    // any lifter bar

struct Impact {
  double time_s = 0.0;  // simulated time of the first step in contact
  std::int32_t particle = 0;
  std::int32_t partner = 0;  // particle id or one of the kWall* ids
  std::int8_t partner_type = 0;
  std::int8_t complete = 0;     // 1 once the contact has ended inside the recording window
  std::int32_t size_class = 0;  // 0-based feed class of `particle`, coarsest first
  double diameter_m = 0.0;
  double normal_speed_m_per_s = 0.0;      // approach speed at the first step in contact
  double tangential_speed_m_per_s = 0.0;  // tangential relative speed at that step
  double reduced_mass_kg = 0.0;           // m* (m_p for a wall)
  // Mass-specific onset energies [J/kg], docs/science.md §5: default 1/2 m* v_n^2 / m_p; LIGGGHTS-PFM
  // 1/2 m* v_n^2 / (m_p + m_q) (m_p for walls); MUSEN 1/2 (2 m*) |v_rel|^2 / m_p.
  double onset_J_per_kg = 0.0;
  double onset_pfm_J_per_kg = 0.0;
  double onset_musen_J_per_kg = 0.0;
  // Normal work of the loading phase (integral of F_n d(delta) until the overlap first stops
  // growing) divided by the particle's mass.
  double contact_work_J_per_kg = 0.0;
  double dissipated_J = 0.0;  // energy the contact dissipated over its whole duration
  double duration_s = 0.0;    // first to last step in contact
  double peak_normal_force_N = 0.0;
};

}  // namespace millpbm::dem
