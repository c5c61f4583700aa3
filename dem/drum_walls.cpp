#include "dem/drum_walls.h"

namespace millpbm::dem {

DrumWalls::DrumWalls(const DrumConfig& drum)
    : radius_m_(0.5 * drum.diameter_m),
      length_m_(drum.length_m),
      facet_plane_m_(drum.facets > 0 ? 0.5 * drum.diameter_m * std::cos(std::numbers::pi / drum.facets)
                                     : 0.5 * drum.diameter_m),
      facets_(drum.facets),
      lifters_(drum.lifters) {
  if (facets_ > 0) facet_step_ = kTwoPi / facets_;
  if (lifters_.count > 0) lifter_step_ = kTwoPi / lifters_.count;
  for (int k = 0; k < facets_; ++k) {
    facet_cos_.push_back(std::cos((k + 0.5) * kTwoPi / facets_));
    facet_sin_.push_back(std::sin((k + 0.5) * kTwoPi / facets_));
  }
}

}  // namespace millpbm::dem
