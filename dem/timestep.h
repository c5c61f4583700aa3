// The time-step rule of docs/science.md §7: resolve the Hertz contact time at the largest expected impact
// speed (dt <= t_c / 20) and the Rayleigh time (dt <= 0.2 t_R, the LIGGGHTS check/timestep/gran
// criterion), over every pair of particle kinds and the walls that can meet.
#pragma once

#include <string>

#include "dem/mill_config.h"

namespace millpbm::dem {

struct TimeStepLimit {
  double impact_speed_m_per_s = 0.0;  // speed used for t_c
  double min_contact_time_s = 0.0;    // shortest Hertz contact time among the possible pairs
  std::string contact_pair;           // which pair ("feed 1.0 mm - feed 1.0 mm", ...)
  double min_rayleigh_time_s = 0.0;
  std::string rayleigh_particle;
  double stable_dt_s = 0.0;  // min(t_c / 20, 0.2 t_R)
  std::string describe() const;
};

inline constexpr double kContactResolution = 20.0;  // steps per contact, docs/science.md §7
inline constexpr double kRayleighFraction = 0.2;    // of the Rayleigh time

// Estimated largest impact speed: shell speed plus a free fall over the drum diameter.
double expected_max_impact_speed_m_per_s(const MillConfig& cfg);
TimeStepLimit time_step_limit(const MillConfig& cfg);
// The dt to use: cfg.run.dt_s if given and stable, else the limit. Throws InputError (naming
// run.dt_s and the numbers) when a user dt exceeds the stable limit.
double choose_time_step_s(const MillConfig& cfg, const TimeStepLimit& limit);

}  // namespace millpbm::dem
