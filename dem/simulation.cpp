#include "dem/simulation.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <random>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "src/common/input_error.h"

namespace millpbm::dem {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Portable uniform [0, 1) from a 64-bit engine (std::uniform_real_distribution is not specified
// bit-for-bit across standard libraries; insertion must not depend on that).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

std::vector<ParticleInit> insert_charge(const MillConfig& cfg) {
  std::mt19937_64 rng(cfg.run.seed);
  std::vector<ParticleInit> out;
  const double rdrum = 0.5 * cfg.drum.diameter_m;
  // Inner free radius: the facet planes lie inside the vertex circle, lifters take their height.
  double rfree = cfg.drum.facets > 0 ? rdrum * std::cos(std::numbers::pi / cfg.drum.facets) : rdrum;
  if (cfg.drum.lifters.count > 0) rfree = rdrum - cfg.drum.lifters.height_m;
  // Brute-force overlap test against a coarse grid would be faster, but insertion is done once and
  // takes milliseconds for thousands of particles.
  auto place = [&](double d_class, int material, bool feed, int cls, std::size_t count, const char* key,
                   const InsertionBox& box, const std::vector<double>& diameters) {
    for (std::size_t k = 0; k < count; ++k) {
      const double d = diameters.empty() ? d_class : diameters[k];
      const double r = 0.5 * d;
      bool placed = false;
      for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
        const double rho = (std::min(rfree, box.max_radius_m) - r - 1e-6) * std::sqrt(uniform01(rng));
        const double phi = kTwoPi * uniform01(rng);
        const double zz = r + 1e-6 + (cfg.drum.length_m - d - 2e-6) * uniform01(rng);
        const double xx = rho * std::cos(phi), yy = rho * std::sin(phi);
        // The whole sphere inside the insertion box.
        if (xx - r < box.lo_m[0] || xx + r > box.hi_m[0] || yy - r < box.lo_m[1] || yy + r > box.hi_m[1] ||
            zz - r < box.lo_m[2] || zz + r > box.hi_m[2])
          continue;
        bool ok = true;
        for (const auto& p : out) {
          const double dx = p.x_m - xx, dy = p.y_m - yy, dz = p.z_m - zz, rs = 0.5 * p.diameter_m + r;
          if (dx * dx + dy * dy + dz * dz < rs * rs) {
            ok = false;
            break;
          }
        }
        if (ok) {
          ParticleInit pi;
          pi.x_m = xx;
          pi.y_m = yy;
          pi.z_m = zz;
          pi.diameter_m = d;
          pi.material = material;
          pi.feed = feed;
          pi.size_class = cls;
          out.push_back(pi);
          placed = true;
        }
      }
      if (!placed)
        throw InputError(
            fmt::format("{}: key '{}': could not insert particle {} of {} (diameter {} m) without "
                        "overlap after 100000 attempts: the charge does not fit in the drum",
                        cfg.source_path, key, k + 1, count, d));
    }
  };
  if (cfg.balls.count > 0)
    place(cfg.balls.diameter_m, cfg.ball_material, false, -1, cfg.balls.count, "balls.count", cfg.ball_box, {});
  for (std::size_t c = 0; c < cfg.feed.size(); ++c)
    place(cfg.feed[c].diameter_m, cfg.feed_material, true, static_cast<int>(c), cfg.feed[c].count, "feed", cfg.feed_box,
          cfg.feed[c].particle_diameters_m);
  return out;
}

Simulation::Simulation(const MillConfig& cfg, double dt_s, std::vector<ParticleInit> particles, bool walls)
    : cfg_(cfg), dt_s_(dt_s), walls_(walls) {
  omega_drum_ = kTwoPi * cfg.drum.speed_rev_per_s;
  radius_drum_m_ = 0.5 * cfg.drum.diameter_m;
  length_m_ = cfg.drum.length_m;
  facets_ = cfg.drum.facets;
  facet_plane_m_ = facets_ > 0 ? radius_drum_m_ * std::cos(std::numbers::pi / facets_) : radius_drum_m_;
  gravity_ = cfg.gravity_m_s2;
  nthreads_ = std::max(1, cfg.run.threads);
  n_materials_ = static_cast<int>(cfg.materials.size());
  pair_constants_.resize(static_cast<std::size_t>(n_materials_ * n_materials_));
  for (int a = 0; a < n_materials_; ++a)
    for (int b = 0; b < n_materials_; ++b) {
      const auto& ma = cfg.materials[a];
      const auto& mb = cfg.materials[b];
      const auto& in = cfg.pair_table[a][b];
      pair_constants_[a * n_materials_ + b] =
          cfg.pair_defined[a][b]
              ? make_pair_constants(ma.youngs_modulus_Pa, ma.poisson_ratio, mb.youngs_modulus_Pa, mb.poisson_ratio,
                                    in.restitution, in.friction, in.rolling_friction)
              : PairConstants{};
    }
  const std::size_t n = particles.size();
  auto resize = [n](auto&... v) { (v.assign(n, {}), ...); };
  resize(x_, y_, z_, vx_, vy_, vz_, wx_, wy_, wz_, fx_, fy_, fz_, tx_, ty_, tz_, radius_, mass_, inv_mass_,
         inv_inertia_, x0_, y0_, z0_, accumulated_energy_, material_, size_class_, feed_);
  double dmin = INFINITY, dmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = particles[i];
    x_[i] = p.x_m;
    y_[i] = p.y_m;
    z_[i] = p.z_m;
    vx_[i] = p.vx;
    vy_[i] = p.vy;
    vz_[i] = p.vz;
    wx_[i] = p.wx;
    wy_[i] = p.wy;
    wz_[i] = p.wz;
    radius_[i] = 0.5 * p.diameter_m;
    mass_[i] =
        cfg.materials[p.material].density_kg_m3 * std::numbers::pi / 6.0 * p.diameter_m * p.diameter_m * p.diameter_m;
    inv_mass_[i] = 1.0 / mass_[i];
    inv_inertia_[i] = 1.0 / (0.4 * mass_[i] * radius_[i] * radius_[i]);
    material_[i] = p.material;
    size_class_[i] = p.size_class;
    feed_[i] = p.feed ? 1 : 0;
    dmin = std::min(dmin, p.diameter_m);
    dmax = std::max(dmax, p.diameter_m);
  }
  // Skin: half the smallest diameter (0.5 mm for the lab mill, as LIGGGHTS' `neighbor 0.0005`).
  skin_m_ = n > 0 ? 0.5 * dmin : 1e-3;
  cell_size_m_ = dmax + skin_m_;
  wall_shear_.assign(12 * n, 0.0);
  wall_fprev_.assign(24 * n, 0.0);
  facet_of_.assign(n, -1);
  for (int k = 0; k < facets_; ++k) {
    facet_cos_.push_back(std::cos((k + 0.5) * kTwoPi / facets_));
    facet_sin_.push_back(std::sin((k + 0.5) * kTwoPi / facets_));
  }
  wall_event_.assign(4 * n, -1);
  wall_contact_.assign(4 * n, 0);
  scratch_.resize(static_cast<std::size_t>(nthreads_));
  for (int t = 1; t < nthreads_; ++t) scratch_[t].f.assign(6 * n, 0.0);
  rebuild_neighbours();
  compute_forces();
}

std::size_t Simulation::feed_count() const {
  return static_cast<std::size_t>(std::count(feed_.begin(), feed_.end(), std::uint8_t{1}));
}

bool Simulation::is_candidate_near_wall(std::size_t i) const {
  if (!walls_) return false;
  const double r = radius_[i], reach = r + skin_m_;
  if (z_[i] < reach || z_[i] > length_m_ - reach) return true;
  double inner = facet_plane_m_;
  if (cfg_.drum.lifters.count > 0) inner = radius_drum_m_ - cfg_.drum.lifters.height_m;
  const double rho2 = x_[i] * x_[i] + y_[i] * y_[i];
  const double lim = std::max(0.0, inner - reach);
  return rho2 > lim * lim;
}

void Simulation::rebuild_neighbours() {
  ++rebuilds_;
  const std::size_t n = size();
  // Cells cover the particles' bounding box (not the drum: a test may use a huge, locally flat
  // drum), with at most about 2 cells per particle so that memory stays bounded.
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t i = 0; i < n; ++i) {
    lo[0] = std::min(lo[0], x_[i]);
    hi[0] = std::max(hi[0], x_[i]);
    lo[1] = std::min(lo[1], y_[i]);
    hi[1] = std::max(hi[1], y_[i]);
    lo[2] = std::min(lo[2], z_[i]);
    hi[2] = std::max(hi[2], z_[i]);
  }
  if (n == 0) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0.0;
  double h = cell_size_m_;
  auto count_cells = [&](double hh, int* nc) {
    double total = 1.0;
    for (int d = 0; d < 3; ++d) {
      nc[d] = std::max(1, static_cast<int>(std::floor((hi[d] - lo[d]) / hh)) + 1);
      total *= nc[d];
    }
    return total;
  };
  int nc3[3];
  while (count_cells(h, nc3) > 2.0 * static_cast<double>(n) + 64.0) h *= 1.25;
  cells_x_ = nc3[0];
  cells_y_ = nc3[1];
  cells_z_ = nc3[2];
  const double lo_xy = lo[0], lo_y = lo[1], lo_z = lo[2], hx = h, hz = h;
  auto cell_coord = [&](double v, double l, double hh, int ncell_d) {
    const int c = static_cast<int>(std::floor((v - l) / hh));
    return std::clamp(c, 0, ncell_d - 1);
  };
  const std::size_t ncell = static_cast<std::size_t>(cells_x_) * cells_y_ * cells_z_;
  cell_start_.assign(ncell + 1, 0);
  cell_particles_.resize(n);
  std::vector<std::uint32_t> cell_of(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cell_coord(x_[i], lo_xy, hx, cells_x_), cy = cell_coord(y_[i], lo_y, hx, cells_y_),
              cz = cell_coord(z_[i], lo_z, hz, cells_z_);
    cell_of[i] = static_cast<std::uint32_t>((cz * cells_y_ + cy) * cells_x_ + cx);
    ++cell_start_[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_particles_[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }
  std::vector<std::uint32_t> new_start(n + 1, 0), new_j;
  new_j.reserve(pair_j_.size() + 16);
  std::vector<std::uint32_t> row;
  for (std::size_t i = 0; i < n; ++i) {
    row.clear();
    const int c = static_cast<int>(cell_of[i]);
    const int cx = c % cells_x_, cy = (c / cells_x_) % cells_y_, cz = c / (cells_x_ * cells_y_);
    for (int dz = -1; dz <= 1; ++dz) {
      const int zc = cz + dz;
      if (zc < 0 || zc >= cells_z_) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int yc = cy + dy;
        if (yc < 0 || yc >= cells_y_) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xc = cx + dx;
          if (xc < 0 || xc >= cells_x_) continue;
          const std::size_t cc = static_cast<std::size_t>((zc * cells_y_ + yc) * cells_x_ + xc);
          for (std::uint32_t q = cell_start_[cc]; q < cell_start_[cc + 1]; ++q) {
            const std::uint32_t j = cell_particles_[q];
            if (j <= i) continue;
            const double ddx = x_[i] - x_[j], ddy = y_[i] - y_[j], ddz = z_[i] - z_[j];
            const double cut = radius_[i] + radius_[j] + skin_m_;
            if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) row.push_back(j);
          }
        }
      }
    }
    std::sort(row.begin(), row.end());
    new_j.insert(new_j.end(), row.begin(), row.end());
    new_start[i + 1] = static_cast<std::uint32_t>(new_j.size());
  }
  // Carry the contact history over: both rows are sorted, so a merge finds the surviving pairs.
  const std::size_t np = new_j.size();
  std::vector<double> new_shear(3 * np, 0.0), new_fprev(6 * np, 0.0);
  std::vector<std::int32_t> new_event(np, -1);
  std::vector<std::uint8_t> new_contact(np, 0);
  if (!pair_start_.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t a = pair_start_[i], ae = pair_start_[i + 1], b = new_start[i], be = new_start[i + 1];
      while (a < ae && b < be) {
        if (pair_j_[a] < new_j[b]) {
          ++a;
        } else if (new_j[b] < pair_j_[a]) {
          ++b;
        } else {
          new_shear[3 * b] = pair_shear_[3 * a];
          new_shear[3 * b + 1] = pair_shear_[3 * a + 1];
          new_shear[3 * b + 2] = pair_shear_[3 * a + 2];
          for (int q = 0; q < 6; ++q) new_fprev[6 * b + q] = pair_fprev_[6 * a + q];
          new_event[b] = pair_event_[a];
          new_contact[b] = pair_contact_[a];
          ++a;
          ++b;
        }
      }
    }
  }
  pair_start_.swap(new_start);
  pair_j_.swap(new_j);
  pair_shear_.swap(new_shear);
  pair_fprev_.swap(new_fprev);
  pair_event_.swap(new_event);
  pair_contact_.swap(new_contact);
  // Rows per thread, balanced by pair count (plus one unit per row for the row overhead).
  thread_i_begin_.assign(static_cast<std::size_t>(nthreads_) + 1, n);
  thread_i_begin_[0] = 0;
  {
    const double total = static_cast<double>(np + n);
    int t = 1;
    for (std::size_t i = 0; i < n && t < nthreads_; ++i) {
      const double done = static_cast<double>(pair_start_[i] + i);
      if (done >= total * t / nthreads_) thread_i_begin_[t++] = i;
    }
    for (; t < nthreads_; ++t) thread_i_begin_[t] = n;
  }
  wall_candidates_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (is_candidate_near_wall(i)) {
      wall_candidates_.push_back(static_cast<std::uint32_t>(i));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    x0_[i] = x_[i];
    y0_[i] = y_[i];
    z0_[i] = z_[i];
  }
  max_disp2_ = 0.0;
}

void Simulation::pair_forces(std::size_t i_begin, std::size_t i_end, const ForceView& f, ThreadScratch& s) {
  const double* __restrict px = x_.data();
  const double* __restrict py = y_.data();
  const double* __restrict pz = z_.data();
  const double* __restrict rad = radius_.data();
  const double dt = dt_s_;
  double dissipated = 0.0;
  for (std::size_t i = i_begin; i < i_end; ++i) {
    const double xi = px[i], yi = py[i], zi = pz[i], ri = rad[i];
    const std::uint32_t pe = pair_start_[i + 1];
    for (std::uint32_t p = pair_start_[i]; p < pe; ++p) {
      const std::uint32_t j = pair_j_[p];
      const double dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
      const double rsum = ri + rad[j];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 >= rsum * rsum) {
        if (pair_contact_[p]) {
          // Close the trapezoid of the last step in contact: half the previous force over this
          // step's relative displacement (the force is zero now).
          const double d = std::sqrt(d2), rj = rad[j];
          const double nx = dx / d, ny = dy / d, nz = dz / d;
          const double ax = ri * wx_[i] + rj * wx_[j], ay = ri * wy_[i] + rj * wy_[j], az = ri * wz_[i] + rj * wz_[j];
          const double vrx = vx_[i] - vx_[j] - (ay * nz - az * ny);
          const double vry = vy_[i] - vy_[j] - (az * nx - ax * nz);
          const double vrz = vz_[i] - vz_[j] - (ax * ny - ay * nx);
          double* fp = &pair_fprev_[6 * p];
          dissipated -= 0.5 * dt *
                        (fp[0] * vrx + fp[1] * vry + fp[2] * vrz + fp[3] * (wx_[i] - wx_[j]) +
                         fp[4] * (wy_[i] - wy_[j]) + fp[5] * (wz_[i] - wz_[j]));
          fp[0] = fp[1] = fp[2] = fp[3] = fp[4] = fp[5] = 0.0;
          pair_contact_[p] = 0;
          pair_shear_[3 * p] = pair_shear_[3 * p + 1] = pair_shear_[3 * p + 2] = 0.0;
          if (pair_event_[p] >= 0) {
            s.pending.push_back(
                {static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), p, 0, 0, 0, 0, 0, pair_event_[p], 1});
            pair_event_[p] = -1;
          }
        }
        continue;
      }
      const double d = std::sqrt(d2);
      const double inv_d = 1.0 / d;
      const double nx = dx * inv_d, ny = dy * inv_d, nz = dz * inv_d;
      const double delta = rsum - d;
      const double rj = rad[j];
      const double rstar = ri * rj / rsum;
      const double mi = mass_[i], mj = mass_[j];
      const double mstar = mi * mj / (mi + mj);
      // Surface velocity of i minus j at the contact point: v_i - v_j - (r_i w_i + r_j w_j) x n.
      const double ax = ri * wx_[i] + rj * wx_[j], ay = ri * wy_[i] + rj * wy_[j], az = ri * wz_[i] + rj * wz_[j];
      const double vrx = vx_[i] - vx_[j] - (ay * nz - az * ny);
      const double vry = vy_[i] - vy_[j] - (az * nx - ax * nz);
      const double vrz = vz_[i] - vz_[j] - (ax * ny - ay * nx);
      const double wrx = wx_[i] - wx_[j], wry = wy_[i] - wy_[j], wrz = wz_[i] - wz_[j];
      const PairConstants& c = pair_constants_[material_[i] * n_materials_ + material_[j]];
      double* sh = &pair_shear_[3 * p];
      const ContactForce cf =
          hertz_mindlin(c, rstar, mstar, nx, ny, nz, delta, vrx, vry, vrz, wrx, wry, wrz, dt, sh[0], sh[1], sh[2]);
      f.fx[i] += cf.fx;
      f.fy[i] += cf.fy;
      f.fz[i] += cf.fz;
      f.fx[j] -= cf.fx;
      f.fy[j] -= cf.fy;
      f.fz[j] -= cf.fz;
      // Lever torques: contact point at -r_i n from i and +r_j n from j; the force on j is -F_t.
      const double cx = ny * cf.ftz - nz * cf.fty, cy = nz * cf.ftx - nx * cf.ftz, cz = nx * cf.fty - ny * cf.ftx;
      f.tx[i] += -ri * cx + cf.mx;
      f.ty[i] += -ri * cy + cf.my;
      f.tz[i] += -ri * cz + cf.mz;
      f.tx[j] += -rj * cx - cf.mx;
      f.ty[j] += -rj * cy - cf.my;
      f.tz[j] += -rj * cz - cf.mz;
      // Energy lost over the step: minus the work of the contact on the relative motion, by the
      // trapezoid rule in the force (velocity Verlet's own energy identity, so that the power
      // balance closes exactly; the rectangle rule overstates the loss by O(dt / t_c)).
      double* fp = &pair_fprev_[6 * p];
      const double lost_J = -0.5 * dt *
                            ((fp[0] + cf.fx) * vrx + (fp[1] + cf.fy) * vry + (fp[2] + cf.fz) * vrz +
                             (fp[3] + cf.mx) * wrx + (fp[4] + cf.my) * wry + (fp[5] + cf.mz) * wrz);
      fp[0] = cf.fx;
      fp[1] = cf.fy;
      fp[2] = cf.fz;
      fp[3] = cf.mx;
      fp[4] = cf.my;
      fp[5] = cf.mz;
      dissipated += lost_J;
      if (!pair_contact_[p]) {
        pair_contact_[p] = 1;
        if (recording_ && (feed_[i] || feed_[j])) {
          const double vn = vrx * nx + vry * ny + vrz * nz;
          const double vr2 = vrx * vrx + vry * vry + vrz * vrz;
          s.pending.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), p, vn,
                               std::sqrt(std::max(0.0, vr2 - vn * vn)), delta, cf.normal_N, vr2, -1, 0});
        }
      } else if (pair_event_[p] >= 0) {
        update_event(events_[pair_event_[p]], delta, cf.normal_N, lost_J);
      }
    }
  }
  s.dissipated += dissipated;
}

void Simulation::update_event(ActiveEvent& ev, double delta, double fn, double dissipated) {
  if (ev.loading) {
    if (delta > ev.delta_prev_m) {
      // Trapezoid rule for the loading work: F_n is sampled at the overlaps of consecutive steps.
      ev.work_J += 0.5 * (fn + ev.fn_prev_N) * (delta - ev.delta_prev_m);
      ev.delta_prev_m = delta;
      ev.fn_prev_N = fn;
    } else {
      ev.loading = 0;
    }
  }
  ev.peak_N = std::max(ev.peak_N, fn);
  ev.dissipated_J += dissipated;
}

void Simulation::wall_contact(std::size_t i, int slot, std::int32_t wall_id, double nx, double ny, double nz,
                              double overlap, double cx, double cy, double cz, const ForceView& f, ThreadScratch& s) {
  (void)cz;
  const double ri = radius_[i];
  // Wall surface velocity at the contact point: the drum turns about +z.
  const double vwx = -omega_drum_ * cy, vwy = omega_drum_ * cx;
  // Surface velocity of i at the contact point (-r n from its centre): v_i - r (w_i x n).
  const double vrx = vx_[i] - vwx - ri * (wy_[i] * nz - wz_[i] * ny);
  const double vry = vy_[i] - vwy - ri * (wz_[i] * nx - wx_[i] * nz);
  const double vrz = vz_[i] - ri * (wx_[i] * ny - wy_[i] * nx);
  const double wrx = wx_[i], wry = wy_[i], wrz = wz_[i] - omega_drum_;
  const std::size_t k = 4 * i + static_cast<std::size_t>(slot);
  double* sh = &wall_shear_[3 * k];
  const PairConstants& c = pair_constants_[material_[i] * n_materials_ + cfg_.drum.material];
  const ContactForce cf =
      hertz_mindlin(c, ri, mass_[i], nx, ny, nz, overlap, vrx, vry, vrz, wrx, wry, wrz, dt_s_, sh[0], sh[1], sh[2]);
  f.fx[i] += cf.fx;
  f.fy[i] += cf.fy;
  f.fz[i] += cf.fz;
  const double tcx = ny * cf.ftz - nz * cf.fty, tcy = nz * cf.ftx - nx * cf.ftz, tcz = nx * cf.fty - ny * cf.ftx;
  f.tx[i] += -ri * tcx + cf.mx;
  f.ty[i] += -ri * tcy + cf.my;
  f.tz[i] += -ri * tcz + cf.mz;
  double* fp = &wall_fprev_[6 * k];
  const double h = 0.5 * dt_s_;
  const double lost_J = -h * ((fp[0] + cf.fx) * vrx + (fp[1] + cf.fy) * vry + (fp[2] + cf.fz) * vrz +
                              (fp[3] + cf.mx) * wrx + (fp[4] + cf.my) * wry + (fp[5] + cf.mz) * wrz);
  s.dissipated += lost_J;
  // The motor keeps omega constant, so it supplies the work of F on the wall velocity and of the
  // rolling torque on the wall's spin (trapezoid rule, as for the loss).
  s.drum_work += h * ((fp[0] + cf.fx) * vwx + (fp[1] + cf.fy) * vwy + (fp[5] + cf.mz) * omega_drum_);
  fp[0] = cf.fx;
  fp[1] = cf.fy;
  fp[2] = cf.fz;
  fp[3] = cf.mx;
  fp[4] = cf.my;
  fp[5] = cf.mz;
  if (!wall_contact_[k]) {
    wall_contact_[k] = 1;
    if (recording_ && feed_[i]) {
      const double vn = vrx * nx + vry * ny + vrz * nz;
      const double vr2 = vrx * vrx + vry * vry + vrz * vrz;
      s.pending.push_back({static_cast<std::int32_t>(i), wall_id, static_cast<std::int64_t>(k), vn,
                           std::sqrt(std::max(0.0, vr2 - vn * vn)), overlap, cf.normal_N, vr2, -1, 0});
    }
  } else if (wall_event_[k] >= 0) {
    update_event(events_[wall_event_[k]], overlap, cf.normal_N, lost_J);
  }
}

void Simulation::wall_forces(std::size_t c_begin, std::size_t c_end, const ForceView& fbuf, ThreadScratch& s) {
  const double theta = drum_angle_rad();
  const int nl = cfg_.drum.lifters.count;
  const double lifter_step = nl > 0 ? kTwoPi / nl : 0.0;
  const double facet_step = facets_ > 0 ? kTwoPi / facets_ : 0.0;
  const double ct = std::cos(theta), st = std::sin(theta);
  for (std::size_t c = c_begin; c < c_end; ++c) {
    const std::size_t i = wall_candidates_[c];
    const double xi = x_[i], yi = y_[i], zi = z_[i], r = radius_[i];
    bool touched[4] = {false, false, false, false};
    const double rho2 = xi * xi + yi * yi;
    // Shell. Only particles within reach of it pay for the atan2 of the facet lookup.
    const double rho = std::sqrt(rho2);
    if (rho + r > facet_plane_m_ && rho > 0.0) {
      if (facets_ > 0) {
        // Facet under the centre = the one with the largest projection of the position on its
        // normal (regular polygon). Found by hill-climbing from the particle's last facet: one
        // or two dot products per step instead of an atan2 and a sincos.
        const double xd = xi * ct + yi * st, yd = -xi * st + yi * ct;  // drum frame
        int k = facet_of_[i];
        if (k < 0) {
          double phi = std::atan2(yd, xd);
          phi -= kTwoPi * std::floor(phi / kTwoPi);
          k = static_cast<int>(phi / facet_step) % facets_;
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
        facet_of_[i] = k;
        const double cphi = facet_cos_[k] * ct - facet_sin_[k] * st, sphi = facet_cos_[k] * st + facet_sin_[k] * ct;
        const double dist = facet_plane_m_ - pk;
        const double overlap = r - dist;
        if (overlap > 0.0) {
          touched[0] = true;
          wall_contact(i, 0, kWallCylinder, -cphi, -sphi, 0.0, overlap, xi + dist * cphi, yi + dist * sphi, zi, fbuf,
                       s);
        }
      } else {
        const double overlap = r - (radius_drum_m_ - rho);
        if (overlap > 0.0) {
          touched[0] = true;
          const double ux = xi / rho, uy = yi / rho;
          wall_contact(i, 0, kWallCylinder, -ux, -uy, 0.0, overlap, radius_drum_m_ * ux, radius_drum_m_ * uy, zi, fbuf,
                       s);
        }
      }
    }
    if (zi < r) {
      touched[1] = true;
      wall_contact(i, 1, kWallCapLow, 0.0, 0.0, 1.0, r - zi, xi, yi, 0.0, fbuf, s);
    }
    if (zi > length_m_ - r) {
      touched[2] = true;
      wall_contact(i, 2, kWallCapHigh, 0.0, 0.0, -1.0, r - (length_m_ - zi), xi, yi, length_m_, fbuf, s);
    }
    if (nl > 0 && rho + r > radius_drum_m_ - cfg_.drum.lifters.height_m) {
      // Nearest lifter bar: a box u in [R - h, R] (radial), |w| <= width/2 (tangential).
      double phi = std::atan2(yi, xi) - theta;
      const double k = std::round(phi / lifter_step);
      const double phik = theta + k * lifter_step;
      const double cp = std::cos(phik), sp = std::sin(phik);
      const double u = xi * cp + yi * sp, w = -xi * sp + yi * cp;
      const double half = 0.5 * cfg_.drum.lifters.width_m;
      const double uq = std::clamp(u, radius_drum_m_ - cfg_.drum.lifters.height_m, radius_drum_m_);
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
        overlap = r + (u - (radius_drum_m_ - cfg_.drum.lifters.height_m));
        nu = -1.0;
      }
      if (overlap > 0.0) {
        touched[3] = true;
        const double nxl = nu * cp - nw * sp, nyl = nu * sp + nw * cp;
        wall_contact(i, 3, kWallLifter, nxl, nyl, 0.0, overlap, uq * cp - wq * sp, uq * sp + wq * cp, zi, fbuf, s);
      }
    }
    for (int slot = 0; slot < 4; ++slot) {
      const std::size_t k = 4 * i + static_cast<std::size_t>(slot);
      if (!touched[slot] && wall_contact_[k]) {
        // Close the trapezoid with the previous force; the wall velocity is taken at the
        // particle centre and the lever arm is dropped: the force is nearly zero at contact end.
        double* fp = &wall_fprev_[6 * k];
        const double vwx = -omega_drum_ * yi, vwy = omega_drum_ * xi;
        s.dissipated -= 0.5 * dt_s_ *
                        (fp[0] * (vx_[i] - vwx) + fp[1] * (vy_[i] - vwy) + fp[2] * vz_[i] + fp[3] * wx_[i] +
                         fp[4] * wy_[i] + fp[5] * (wz_[i] - omega_drum_));
        s.drum_work += 0.5 * dt_s_ * (fp[0] * vwx + fp[1] * vwy + fp[5] * omega_drum_);
        fp[0] = fp[1] = fp[2] = fp[3] = fp[4] = fp[5] = 0.0;
        wall_contact_[k] = 0;
        wall_shear_[3 * k] = wall_shear_[3 * k + 1] = wall_shear_[3 * k + 2] = 0.0;
        if (wall_event_[k] >= 0) {
          s.pending.push_back(
              {static_cast<std::int32_t>(i), 0, static_cast<std::int64_t>(k), 0, 0, 0, 0, 0, wall_event_[k], 1});
          wall_event_[k] = -1;
        }
      }
    }
  }
}

std::int32_t Simulation::new_event() {
  if (free_event_ >= 0) {
    const std::int32_t e = free_event_;
    free_event_ = events_[e].next_free;
    events_[e] = ActiveEvent{};
    return e;
  }
  events_.push_back(ActiveEvent{});
  return static_cast<std::int32_t>(events_.size() - 1);
}

void Simulation::finish_event(std::int32_t e, bool complete) {
  ActiveEvent& ev = events_[e];
  const double duration = static_cast<double>(step_ - ev.start_step) * dt_s_;
  for (std::int32_t rec : {ev.record_i, ev.record_j}) {
    if (rec < 0) continue;
    Impact& im = impacts_[rec];
    im.contact_work_J_per_kg = ev.work_J * inv_mass_[im.particle];
    im.dissipated_J = ev.dissipated_J;
    im.duration_s = duration;
    im.peak_normal_force_N = ev.peak_N;
    im.complete = complete ? 1 : 0;
  }
  ev.next_free = free_event_;
  free_event_ = e;
}

void Simulation::process_pending(ThreadScratch& s) {
  for (const Pending& pd : s.pending) {
    if (pd.is_end) {
      finish_event(pd.event, true);
      continue;
    }
    const std::int32_t e = new_event();
    ActiveEvent& ev = events_[e];
    ev.start_step = step_;
    ev.delta_prev_m = pd.delta;
    ev.fn_prev_N = pd.fn;
    ev.work_J = 0.5 * pd.fn * pd.delta;  // trapezoid from zero overlap, zero force
    ev.peak_N = pd.fn;
    const bool wall = pd.partner < 0;
    const double approach = std::max(0.0, -pd.vn);
    auto make_record = [&](std::int32_t p, std::int32_t q) {
      Impact im;
      im.time_s = time_s();
      im.particle = p;
      im.partner = q;
      im.partner_type =
          static_cast<std::int8_t>(wall ? PartnerType::kWall : (feed_[q] ? PartnerType::kFeed : PartnerType::kBall));
      im.size_class = size_class_[p];
      im.diameter_m = 2.0 * radius_[p];
      im.normal_speed_m_per_s = approach;
      im.tangential_speed_m_per_s = pd.vt;
      const double mp = mass_[p];
      const double mq = wall ? INFINITY : mass_[q];
      const double mstar = wall ? mp : mp * mq / (mp + mq);
      im.reduced_mass_kg = mstar;
      im.onset_J_per_kg = 0.5 * mstar * approach * approach / mp;
      im.onset_pfm_J_per_kg = wall ? im.onset_J_per_kg : 0.5 * mstar * approach * approach / (mp + mq);
      im.onset_musen_J_per_kg = mstar * pd.vrel2 / mp;
      accumulated_energy_[p] += im.onset_J_per_kg;
      impacts_.push_back(im);
      return static_cast<std::int32_t>(impacts_.size() - 1);
    };
    if (feed_[pd.i]) ev.record_i = make_record(pd.i, pd.partner);
    if (!wall && feed_[pd.partner]) ev.record_j = make_record(pd.partner, pd.i);
    if (wall)
      wall_event_[pd.slot] = e;
    else
      pair_event_[pd.slot] = e;
  }
  s.pending.clear();
}

void Simulation::compute_forces() {
  const std::size_t n = size();
  for (std::size_t i = 0; i < n; ++i) {
    fx_[i] = 0.0;
    fy_[i] = -gravity_ * mass_[i];
    fz_[i] = 0.0;
    tx_[i] = ty_[i] = tz_[i] = 0.0;
  }
  // Every thread (the serial path too) accumulates into its own 6N buffer; the buffers are added
  // to the gravity-initialised arrays below, in thread order.
  // Thread 0 (and the serial path) accumulates straight into the gravity-initialised arrays; the
  // other threads into their own buffers, added below in thread order.
  const ForceView main_view{fx_.data(), fy_.data(), fz_.data(), tx_.data(), ty_.data(), tz_.data()};
  if (nthreads_ == 1) {
    ThreadScratch& s = scratch_[0];
    pair_forces(0, n, main_view, s);
    wall_forces(0, wall_candidates_.size(), main_view, s);
  } else {
#pragma omp parallel num_threads(nthreads_)
    {
#ifdef _OPENMP
      const int t = omp_get_thread_num();
#else
      const int t = 0;
#endif
      ThreadScratch& s = scratch_[static_cast<std::size_t>(t)];
      ForceView view = main_view;
      if (t > 0) {
        double* f = s.f.data();
        std::memset(f, 0, 6 * n * sizeof(double));
        view = {f, f + n, f + 2 * n, f + 3 * n, f + 4 * n, f + 5 * n};
      }
      // Only thread 0 writes the main arrays and the others only their buffers, so no barrier is
      // needed before the reduction after the parallel region.
      pair_forces(thread_i_begin_[t], thread_i_begin_[t + 1], view, s);
      const std::size_t nc = wall_candidates_.size();
      wall_forces(nc * t / nthreads_, nc * (t + 1) / nthreads_, view, s);
#pragma omp barrier
      // Reduce the buffers of threads 1.. into the main arrays, each thread a slice of particles,
      // adding the buffers in thread order: the sum order depends only on the thread count.
      const std::size_t ib = n * t / nthreads_, ie = n * (t + 1) / nthreads_;
      for (int q = 1; q < nthreads_; ++q) {
        const double* f = scratch_[q].f.data();
        for (std::size_t i = ib; i < ie; ++i) {
          fx_[i] += f[i];
          fy_[i] += f[n + i];
          fz_[i] += f[2 * n + i];
          tx_[i] += f[3 * n + i];
          ty_[i] += f[4 * n + i];
          tz_[i] += f[5 * n + i];
        }
      }
    }
  }
  for (int t = 0; t < nthreads_; ++t) {
    if (recording_) {
      drum_work_J_ += scratch_[t].drum_work;
      dissipated_J_ += scratch_[t].dissipated;
    }
    scratch_[t].drum_work = scratch_[t].dissipated = 0.0;
    process_pending(scratch_[t]);
  }
}

void Simulation::run(std::uint64_t steps) {
  const std::size_t n = size();
  const double dt = dt_s_, half = 0.5 * dt_s_;
  const double trigger2 = 0.25 * skin_m_ * skin_m_;  // rebuild when a particle moved skin/2
  double* __restrict px = x_.data();
  double* __restrict py = y_.data();
  double* __restrict pz = z_.data();
  double* __restrict vx = vx_.data();
  double* __restrict vy = vy_.data();
  double* __restrict vz = vz_.data();
  double* __restrict wx = wx_.data();
  double* __restrict wy = wy_.data();
  double* __restrict wz = wz_.data();
  const double* __restrict fx = fx_.data();
  const double* __restrict fy = fy_.data();
  const double* __restrict fz = fz_.data();
  const double* __restrict tx = tx_.data();
  const double* __restrict ty = ty_.data();
  const double* __restrict tz = tz_.data();
  const double* __restrict im = inv_mass_.data();
  const double* __restrict ii = inv_inertia_.data();
  const double* __restrict x0 = x0_.data();
  const double* __restrict y0 = y0_.data();
  const double* __restrict z0 = z0_.data();
  for (std::uint64_t s = 0; s < steps; ++s) {
    double maxd2 = max_disp2_;
#pragma omp simd reduction(max : maxd2)
    for (std::size_t i = 0; i < n; ++i) {
      vx[i] += half * fx[i] * im[i];
      vy[i] += half * fy[i] * im[i];
      vz[i] += half * fz[i] * im[i];
      wx[i] += half * tx[i] * ii[i];
      wy[i] += half * ty[i] * ii[i];
      wz[i] += half * tz[i] * ii[i];
      px[i] += dt * vx[i];
      py[i] += dt * vy[i];
      pz[i] += dt * vz[i];
      const double dx = px[i] - x0[i], dy = py[i] - y0[i], dz = pz[i] - z0[i];
      maxd2 = std::max(maxd2, dx * dx + dy * dy + dz * dz);
    }
    max_disp2_ = maxd2;
    ++step_;
    if (max_disp2_ > trigger2) rebuild_neighbours();
    compute_forces();
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i) {
      vx[i] += half * fx[i] * im[i];
      vy[i] += half * fy[i] * im[i];
      vz[i] += half * fz[i] * im[i];
      wx[i] += half * tx[i] * ii[i];
      wy[i] += half * ty[i] * ii[i];
      wz[i] += half * tz[i] * ii[i];
    }
    if (recording_) ++window_steps_;
  }
}

void Simulation::start_recording() {
  impacts_.clear();
  events_.clear();
  free_event_ = -1;
  std::fill(pair_event_.begin(), pair_event_.end(), -1);
  std::fill(wall_event_.begin(), wall_event_.end(), -1);
  std::fill(accumulated_energy_.begin(), accumulated_energy_.end(), 0.0);
  drum_work_J_ = dissipated_J_ = 0.0;
  window_steps_ = 0;
  const EnergyState e = energy();
  window_start_energy_J_ = e.kinetic_J + e.potential_J;
  recording_ = true;
}

void Simulation::stop_recording() {
  // Contacts still open at the end of the window keep their partial values, marked incomplete.
  for (auto& e : pair_event_)
    if (e >= 0) {
      finish_event(e, false);
      e = -1;
    }
  for (auto& e : wall_event_)
    if (e >= 0) {
      finish_event(e, false);
      e = -1;
    }
  recording_ = false;
}

EnergyState Simulation::energy() const {
  EnergyState e;
  const std::size_t n = size();
  for (std::size_t i = 0; i < n; ++i) {
    e.kinetic_J += 0.5 * mass_[i] * (vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]) +
                   0.5 / inv_inertia_[i] * (wx_[i] * wx_[i] + wy_[i] * wy_[i] + wz_[i] * wz_[i]);
    e.potential_J += mass_[i] * gravity_ * y_[i];
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t p = pair_start_[i]; p < pair_start_[i + 1]; ++p) {
      const std::uint32_t j = pair_j_[p];
      const double dx = x_[i] - x_[j], dy = y_[i] - y_[j], dz = z_[i] - z_[j];
      const double delta = radius_[i] + radius_[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (delta <= 0.0) continue;
      const PairConstants& c = pair_constants_[material_[i] * n_materials_ + material_[j]];
      e.elastic_J +=
          hertz_elastic_energy_J(radius_[i] * radius_[j] / (radius_[i] + radius_[j]), c.youngs_star_Pa, delta);
    }
  if (walls_) {
    for (std::size_t i = 0; i < n; ++i) {
      const PairConstants& c = pair_constants_[material_[i] * n_materials_ + cfg_.drum.material];
      const double r = radius_[i];
      if (z_[i] < r) e.elastic_J += hertz_elastic_energy_J(r, c.youngs_star_Pa, r - z_[i]);
      if (z_[i] > length_m_ - r) e.elastic_J += hertz_elastic_energy_J(r, c.youngs_star_Pa, r - (length_m_ - z_[i]));
      if (facets_ == 0) {
        const double ov = r - (radius_drum_m_ - std::sqrt(x_[i] * x_[i] + y_[i] * y_[i]));
        if (ov > 0.0) e.elastic_J += hertz_elastic_energy_J(r, c.youngs_star_Pa, ov);
      }
    }
  }
  return e;
}

double Simulation::max_escape_m() const {
  double worst = 0.0;
  for (std::size_t i = 0; i < size(); ++i) {
    const double rho = std::sqrt(x_[i] * x_[i] + y_[i] * y_[i]);
    worst = std::max({worst, rho - radius_drum_m_, -z_[i], z_[i] - length_m_});
  }
  return worst;
}

std::size_t Simulation::active_contacts() const {
  std::size_t c = 0;
  for (auto v : pair_contact_) c += v;
  for (auto v : wall_contact_) c += v;
  return c;
}

// Every per-particle and per-contact double array, in checkpoint order: one list for the memory
// count, the checkpoint and the restart, so that a new array cannot be forgotten in one of them.
std::array<std::vector<double>*, 27> Simulation::double_arrays() {
  return {&x_,
          &y_,
          &z_,
          &vx_,
          &vy_,
          &vz_,
          &wx_,
          &wy_,
          &wz_,
          &fx_,
          &fy_,
          &fz_,
          &tx_,
          &ty_,
          &tz_,
          &radius_,
          &mass_,
          &inv_mass_,
          &inv_inertia_,
          &x0_,
          &y0_,
          &z0_,
          &accumulated_energy_,
          &pair_shear_,
          &wall_shear_,
          &pair_fprev_,
          &wall_fprev_};
}

std::array<const std::vector<double>*, 27> Simulation::double_arrays() const {
  const auto mutable_arrays = const_cast<Simulation*>(this)->double_arrays();
  std::array<const std::vector<double>*, 27> out{};
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = mutable_arrays[i];
  return out;
}

std::size_t Simulation::memory_bytes() const {
  auto b = [](const auto& v) { return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type); };
  std::size_t total = 0;
  for (const auto* v : double_arrays())
    total += b(*v);
  total += b(material_) + b(size_class_) + b(feed_) + b(pair_start_) + b(pair_j_) + b(pair_event_) + b(pair_contact_) +
           b(wall_event_) + b(wall_contact_) + b(wall_candidates_) + b(facet_of_) + b(cell_start_) +
           b(cell_particles_) + b(events_);
  for (const auto& s : scratch_) total += b(s.f) + b(s.pending);
  return total;
}

// ---- checkpoint ---------------------------------------------------------------------------------

namespace {
constexpr char kCheckpointMagic[16] = "MILLPBM-DEM-CK1";

template <class T>
void put(std::ofstream& os, const T& v) {
  os.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void put_vec(std::ofstream& os, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  put(os, n);
  if (n) os.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void get(std::ifstream& is, T& v) {
  is.read(reinterpret_cast<char*>(&v), sizeof(T));
}
template <class T>
void get_vec(std::ifstream& is, std::vector<T>& v) {
  std::uint64_t n = 0;
  get(is, n);
  if (!is || n > (std::uint64_t{1} << 34)) throw std::runtime_error("corrupt checkpoint");
  v.resize(n);
  if (n) is.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
}  // namespace

void Simulation::save_checkpoint(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) throw std::runtime_error("cannot write checkpoint " + tmp);
    os.write(kCheckpointMagic, sizeof kCheckpointMagic);
    const std::uint64_t n = size();
    put(os, n);
    put(os, dt_s_);
    put(os, nthreads_);
    put(os, step_);
    put(os, window_steps_);
    put(os, rebuilds_);
    put(os, static_cast<std::uint8_t>(recording_));
    put(os, drum_work_J_);
    put(os, dissipated_J_);
    put(os, window_start_energy_J_);
    put(os, max_disp2_);
    put(os, free_event_);
    for (const auto* v : double_arrays())
      put_vec(os, *v);
    put_vec(os, material_);
    put_vec(os, size_class_);
    put_vec(os, feed_);
    put_vec(os, pair_start_);
    put_vec(os, pair_j_);
    put_vec(os, pair_event_);
    put_vec(os, pair_contact_);
    put_vec(os, wall_event_);
    put_vec(os, wall_contact_);
    put_vec(os, wall_candidates_);
    put_vec(os, facet_of_);
    put_vec(os, thread_i_begin_);
    put_vec(os, events_);
    put_vec(os, impacts_);
    if (!os) throw std::runtime_error("error writing checkpoint " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename checkpoint to " + path);
}

void Simulation::load_checkpoint(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) throw InputError(path + ": cannot open checkpoint");
  char magic[16] = {};
  is.read(magic, sizeof magic);
  if (!is || std::memcmp(magic, kCheckpointMagic, sizeof magic) != 0)
    throw InputError(path + ": not a millpbm DEM checkpoint (bad magic)");
  std::uint64_t n = 0;
  get(is, n);
  double dt = 0.0;
  get(is, dt);
  int threads = 0;
  get(is, threads);
  if (n != size())
    throw InputError(fmt::format("{}: checkpoint has {} particles, the mill file gives {}", path, n, size()));
  if (dt != dt_s_) throw InputError(fmt::format("{}: checkpoint dt {} s differs from the run's {} s", path, dt, dt_s_));
  if (threads != nthreads_)
    throw InputError(
        fmt::format("{}: checkpoint was written with {} threads, this run uses {} (results would "
                    "not continue bit-identically)",
                    path, threads, nthreads_));
  get(is, step_);
  get(is, window_steps_);
  get(is, rebuilds_);
  std::uint8_t rec = 0;
  get(is, rec);
  recording_ = rec != 0;
  get(is, drum_work_J_);
  get(is, dissipated_J_);
  get(is, window_start_energy_J_);
  get(is, max_disp2_);
  get(is, free_event_);
  for (auto* v : double_arrays())
    get_vec(is, *v);
  get_vec(is, material_);
  get_vec(is, size_class_);
  get_vec(is, feed_);
  get_vec(is, pair_start_);
  get_vec(is, pair_j_);
  get_vec(is, pair_event_);
  get_vec(is, pair_contact_);
  get_vec(is, wall_event_);
  get_vec(is, wall_contact_);
  get_vec(is, wall_candidates_);
  get_vec(is, facet_of_);
  get_vec(is, thread_i_begin_);
  get_vec(is, events_);
  get_vec(is, impacts_);
  if (!is) throw InputError(path + ": truncated checkpoint");
}

}  // namespace millpbm::dem
