// Legacy-format VTK files for ParaView: the particles (velocity, diameter, class, accumulated
// specific impact energy) and the drum surface at the current angle. Written directly to the path
// given: `millpbm dem` writes them into its output set's staging folder.
#pragma once

#include <string>

#include "dem/mill_config.h"

namespace millpbm::dem {

class Simulation;

// POLYDATA points with point data: diameter_m, velocity_m_per_s (vector), size_class (-1 balls,
// 1.. feed, coarsest first), feed (0/1), accumulated_energy_J_per_kg.
void write_particles_vtk(const Simulation& sim, const std::string& path);
// The shell (facets, or 128 segments for the exact cylinder), the two end walls and the lifters.
void write_drum_vtk(const MillConfig& cfg, double angle_rad, const std::string& path);

}  // namespace millpbm::dem
