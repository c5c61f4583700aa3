// The drum's contact geometry: the shell (an exact cylinder or a regular n-gon whose vertices lie
// on D/2, as the LIGGGHTS drum.stl), the end walls at z = 0 and z = L and the lifter bars, all
// turning counter-clockwise about +z with the drum. It only answers where a sphere touches a wall
// (normal, overlap, contact point); the contact law and the energy bookkeeping are the engine's.
// The touch test is in this header so that it inlines into the engine's wall loop.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "src/spectra/impact.h"
#include "dem/mill_config.h"

namespace millpbm::dem {

// Each particle has one contact slot per wall kind, each with its own tangential history.
inline constexpr int kWallSlots = 4;
inline constexpr int kSlotShell = 0, kSlotCapLow = 1, kSlotCapHigh = 2, kSlotLifter = 3;

// Where a sphere touches a wall: unit normal from the wall into the sphere, overlap and contact
// point on the wall surface (lab frame).
struct WallTouch {
  double nx, ny, nz, overlap_m, cx, cy, cz;
};

// The drum's angle and its sine and cosine, computed once per step.
struct DrumPose {
  double angle_rad, cos_angle, sin_angle;
};

class DrumWalls {
 public:
  explicit DrumWalls(const DrumConfig& drum);

  double radius_m() const { return radius_m_; }
  double length_m() const { return length_m_; }
  int facets() const { return facets_; }
  // Distance of the facet planes from the axis (= the radius for an exact cylinder).
  double facet_plane_m() const { return facet_plane_m_; }
  static DrumPose pose(double angle_rad) { return {angle_rad, std::cos(angle_rad), std::sin(angle_rad)}; }

  // True when a sphere of radius r at (x, y, z) may touch a wall before the next neighbour
  // rebuild, i.e. within r + skin of the end walls or of the innermost shell surface.
  bool within_reach(double x, double y, double z, double r, double skin_m) const {
    const double reach = r + skin_m;
    if (z < reach || z > length_m_ - reach) return true;
    const double inner = lifters_.count > 0 ? radius_m_ - lifters_.height_m : facet_plane_m_;
    const double rho2 = x * x + y * y;
    const double lim = std::max(0.0, inner - reach);
    return rho2 > lim * lim;
  }

  // Calls on_touch(slot, wall_id, WallTouch) for every wall that the sphere of radius r at
  // (x, y, z) overlaps, in slot order (shell, low end, high end, nearest lifter). `facet_hint`
  // is the facet found for this particle last time (-1 for none) and is updated: the facet under
  // the particle is found by hill-climbing from it on the projections onto the facet normals
  // (exact for a regular polygon: one or two dot products instead of an atan2 and a sincos).
  template <class OnTouch>
  void touches(double xi, double yi, double zi, double r, const DrumPose& pose, std::int32_t& facet_hint,
               OnTouch&& on_touch) const {
    const double ct = pose.cos_angle, st = pose.sin_angle;
    const double rho = std::sqrt(xi * xi + yi * yi);
    // Shell. Only particles within reach of it pay for the facet lookup.
    if (rho + r > facet_plane_m_ && rho > 0.0) {
      if (facets_ > 0) {
        // Facet under the centre = the one with the largest projection of the position on its
        // normal (regular polygon).
        const double xd = xi * ct + yi * st, yd = -xi * st + yi * ct;  // drum frame
        int k = facet_hint;
        if (k < 0) {
          double phi = std::atan2(yd, xd);
          phi -= kTwoPi * std::floor(phi / kTwoPi);
          k = static_cast<int>(phi / facet_step_) % facets_;
        }
        auto proj = [&](int q) { return xd * facet_cos_[q] + yd * facet_sin_[q]; };
        double pk = proj(k);
        for (;;) {
          const int kn = k + 1 == facets_ ? 0 : k + 1;
          const double pn = proj(kn);
          if (pn <= pk) break;
          k = kn;
          pk = pn;
        }
        for (;;) {
          const int kp = k == 0 ? facets_ - 1 : k - 1;
          const double pp = proj(kp);
          if (pp <= pk) break;
          k = kp;
          pk = pp;
        }
        facet_hint = k;
        const double cphi = facet_cos_[k] * ct - facet_sin_[k] * st, sphi = facet_cos_[k] * st + facet_sin_[k] * ct;
        const double dist = facet_plane_m_ - pk;
        const double overlap = r - dist;
        if (overlap > 0.0)
          on_touch(kSlotShell, kWallCylinder,
                   WallTouch{-cphi, -sphi, 0.0, overlap, xi + dist * cphi, yi + dist * sphi, zi});
      } else {
        const double overlap = r - (radius_m_ - rho);
        if (overlap > 0.0) {
          const double ux = xi / rho, uy = yi / rho;
          on_touch(kSlotShell, kWallCylinder, WallTouch{-ux, -uy, 0.0, overlap, radius_m_ * ux, radius_m_ * uy, zi});
        }
      }
    }
    if (zi < r) on_touch(kSlotCapLow, kWallCapLow, WallTouch{0.0, 0.0, 1.0, r - zi, xi, yi, 0.0});
    if (zi > length_m_ - r)
      on_touch(kSlotCapHigh, kWallCapHigh, WallTouch{0.0, 0.0, -1.0, r - (length_m_ - zi), xi, yi, length_m_});
    if (lifters_.count > 0 && rho + r > radius_m_ - lifters_.height_m) {
      // Nearest lifter bar: a box u in [R - h, R] (radial), |w| <= width/2 (tangential).
      const double theta = pose.angle_rad;
      const double phi = std::atan2(yi, xi) - theta;
      const double k = std::round(phi / lifter_step_);
      const double phik = theta + k * lifter_step_;
      const double cp = std::cos(phik), sp = std::sin(phik);
      const double u = xi * cp + yi * sp, w = -xi * sp + yi * cp;
      const double half = 0.5 * lifters_.width_m;
      const double uq = std::clamp(u, radius_m_ - lifters_.height_m, radius_m_);
      const double wq = std::clamp(w, -half, half);
      const double du = u - uq, dw = w - wq;
      const double dd = std::sqrt(du * du + dw * dw);
      double overlap = 0.0, nu = 0.0, nw = 0.0;
      if (dd > 0.0 && dd < r) {
        overlap = r - dd;
        nu = du / dd;
        nw = dw / dd;
      } else if (dd == 0.0) {
        // Centre inside the bar (only after a violent event): push it out radially inwards.
        overlap = r + (u - (radius_m_ - lifters_.height_m));
        nu = -1.0;
      }
      if (overlap > 0.0) {
        const double nxl = nu * cp - nw * sp, nyl = nu * sp + nw * cp;
        on_touch(kSlotLifter, kWallLifter, WallTouch{nxl, nyl, 0.0, overlap, uq * cp - wq * sp, uq * sp + wq * cp, zi});
      }
    }
  }

 private:
  static constexpr double kTwoPi = 2.0 * std::numbers::pi;

  double radius_m_, length_m_, facet_plane_m_;
  int facets_;
  double facet_step_ = 0.0, lifter_step_ = 0.0;  // 2π/n
  LifterConfig lifters_;
  std::vector<double> facet_cos_, facet_sin_;  // facet normals in the drum frame
};

}  // namespace millpbm::dem
