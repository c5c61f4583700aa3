#include "dem/vtk_writer.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "dem/simulation.h"

namespace millpbm::dem {
namespace {
void finish(std::ofstream& os, const std::string& path) {
  os.close();
  if (!os) throw std::runtime_error("error writing " + path);
}
}  // namespace

void write_particles_vtk(const Simulation& sim, const std::string& path) {
  std::ofstream os(path, std::ios::trunc);
  if (!os) throw std::runtime_error("cannot write " + path);
  const std::size_t n = sim.size();
  os << "# vtk DataFile Version 3.0\nmillpbm dem particles t=" << sim.time_s() << " s\nASCII\nDATASET POLYDATA\n";
  os << "POINTS " << n << " double\n";
  for (std::size_t i = 0; i < n; ++i) os << fmt::format("{:.7g} {:.7g} {:.7g}\n", sim.x(i), sim.y(i), sim.z(i));
  os << "VERTICES " << n << " " << 2 * n << "\n";
  for (std::size_t i = 0; i < n; ++i) os << "1 " << i << "\n";
  os << "POINT_DATA " << n << "\nSCALARS diameter_m double 1\nLOOKUP_TABLE default\n";
  for (std::size_t i = 0; i < n; ++i) os << fmt::format("{:.7g}\n", 2.0 * sim.radius_m(i));
  os << "VECTORS velocity_m_per_s double\n";
  for (std::size_t i = 0; i < n; ++i) os << fmt::format("{:.7g} {:.7g} {:.7g}\n", sim.vx(i), sim.vy(i), sim.vz(i));
  os << "SCALARS size_class int 1\nLOOKUP_TABLE default\n";
  for (std::size_t i = 0; i < n; ++i) os << (sim.is_feed(i) ? sim.size_class(i) + 1 : -1) << "\n";
  os << "SCALARS feed int 1\nLOOKUP_TABLE default\n";
  for (std::size_t i = 0; i < n; ++i) os << (sim.is_feed(i) ? 1 : 0) << "\n";
  os << "SCALARS accumulated_energy_J_per_kg double 1\nLOOKUP_TABLE default\n";
  for (std::size_t i = 0; i < n; ++i) os << fmt::format("{:.7g}\n", sim.accumulated_energy_J_per_kg(i));
  finish(os, path);
}

void write_drum_vtk(const MillConfig& cfg, double angle_rad, const std::string& path) {
  std::ofstream os(path, std::ios::trunc);
  if (!os) throw std::runtime_error("cannot write " + path);
  const int nseg = cfg.drum.facets > 0 ? cfg.drum.facets : 128;
  const double r = 0.5 * cfg.drum.diameter_m, len = cfg.drum.length_m;
  std::vector<std::array<double, 3>> pts;
  for (int k = 0; k < nseg; ++k) {
    const double a = angle_rad + 2.0 * std::numbers::pi * k / nseg;
    pts.push_back({r * std::cos(a), r * std::sin(a), 0.0});
    pts.push_back({r * std::cos(a), r * std::sin(a), len});
  }
  std::vector<std::vector<int>> polys;
  for (int k = 0; k < nseg; ++k) {
    const int k1 = (k + 1) % nseg;
    polys.push_back({2 * k, 2 * k1, 2 * k1 + 1, 2 * k + 1});
  }
  std::vector<int> cap0, cap1;
  for (int k = 0; k < nseg; ++k) {
    cap0.push_back(2 * k);
    cap1.push_back(2 * k + 1);
  }
  polys.push_back(cap0);
  polys.push_back(cap1);
  const auto& lf = cfg.drum.lifters;
  for (int l = 0; l < lf.count; ++l) {
    const double a = angle_rad + 2.0 * std::numbers::pi * l / lf.count;
    const double c = std::cos(a), s = std::sin(a);
    const int base = static_cast<int>(pts.size());
    for (double z : {0.0, len})
      for (auto [u, w] : {std::pair{r - lf.height_m, -0.5 * lf.width_m}, std::pair{r - lf.height_m, 0.5 * lf.width_m},
                          std::pair{r, 0.5 * lf.width_m}, std::pair{r, -0.5 * lf.width_m}})
        pts.push_back({u * c - w * s, u * s + w * c, z});
    polys.push_back({base, base + 1, base + 5, base + 4});      // inner face
    polys.push_back({base + 1, base + 2, base + 6, base + 5});  // side
    polys.push_back({base + 3, base, base + 4, base + 7});      // side
  }
  os << "# vtk DataFile Version 3.0\nmillpbm dem drum\nASCII\nDATASET POLYDATA\nPOINTS " << pts.size() << " double\n";
  for (const auto& p : pts) os << fmt::format("{:.7g} {:.7g} {:.7g}\n", p[0], p[1], p[2]);
  std::size_t total = 0;
  for (const auto& p : polys) total += p.size() + 1;
  os << "POLYGONS " << polys.size() << " " << total << "\n";
  for (const auto& p : polys) {
    os << p.size();
    for (int v : p) os << " " << v;
    os << "\n";
  }
  finish(os, path);
}

}  // namespace millpbm::dem
