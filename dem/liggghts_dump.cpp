#include "dem/liggghts_dump.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "dem/contact_model.h"
#include "dem/liggghts_input.h"

namespace millpbm::dem {

// ---- binary dump -------------------------------------------------------------------------------

BinaryDumpReader::BinaryDumpReader(std::FILE* stream, std::string name, std::size_t atoms)
    : stream_(stream), name_(std::move(name)), atoms_(atoms) {}

void BinaryDumpReader::read_exactly(void* dst, std::size_t bytes, const char* what) {
  if (std::fread(dst, 1, bytes, stream_) != bytes)
    throw std::runtime_error(fmt::format("{}: frame {} ends inside its {} (truncated dump)", name_, frames_ + 1, what));
}

bool BinaryDumpReader::next(DumpFrame& f) {
  // DumpCustom::header_binary (LIGGGHTS 3.8): step and atom count (bigint), triclinic flag,
  // boundary[3][2] (int), box bounds (6 double), size_one and the number of chunks (int); then per
  // chunk an int n and n doubles.
  std::int64_t step = 0;
  const std::size_t got = std::fread(&step, 1, sizeof step, stream_);
  if (got == 0 && std::feof(stream_)) return false;
  if (got != sizeof step) throw std::runtime_error(fmt::format("{}: truncated frame header", name_));
  std::int64_t natoms = 0;
  std::int32_t triclinic = 0, boundary[6], size_one = 0, chunks = 0;
  double box[6];
  read_exactly(&natoms, sizeof natoms, "header");
  read_exactly(&triclinic, sizeof triclinic, "header");
  read_exactly(boundary, sizeof boundary, "header");
  read_exactly(box, sizeof box, "header");
  if (triclinic) throw std::runtime_error(fmt::format("{}: a triclinic box (expected the orthogonal box of the mill)", name_));
  read_exactly(&size_one, sizeof size_one, "header");
  read_exactly(&chunks, sizeof chunks, "header");
  constexpr int kColumns = 7;  // id x y z vx vy vz
  if (size_one != kColumns || chunks < 1 || natoms < 0)
    throw std::runtime_error(fmt::format(
        "{}: frame {} has {} columns in {} chunks (expected `dump custom ... id x y z vx vy vz`, binary)", name_,
        frames_ + 1, size_one, chunks));
  f.step = step;
  for (auto* v : {&f.x, &f.y, &f.z, &f.vx, &f.vy, &f.vz}) v->assign(atoms_, std::nan(""));
  std::int64_t seen = 0;
  for (std::int32_t c = 0; c < chunks; ++c) {
    std::int32_t n = 0;
    read_exactly(&n, sizeof n, "chunk size");
    if (n < 0 || n % kColumns != 0 || static_cast<std::size_t>(n / kColumns) > atoms_)
      throw std::runtime_error(fmt::format("{}: frame {} has a chunk of {} values", name_, frames_ + 1, n));
    chunk_.resize(static_cast<std::size_t>(n));
    read_exactly(chunk_.data(), chunk_.size() * sizeof(double), "atoms");
    for (std::size_t r = 0; r + kColumns <= chunk_.size(); r += kColumns) {
      const auto id = static_cast<std::int64_t>(std::llround(chunk_[r]));
      if (id < 1 || static_cast<std::size_t>(id) > atoms_)
        throw std::runtime_error(fmt::format("{}: frame {} has atom id {} (the charge has {})", name_, frames_ + 1, id, atoms_));
      const auto i = static_cast<std::size_t>(id - 1);
      f.x[i] = chunk_[r + 1], f.y[i] = chunk_[r + 2], f.z[i] = chunk_[r + 3];
      f.vx[i] = chunk_[r + 4], f.vy[i] = chunk_[r + 5], f.vz[i] = chunk_[r + 6];
      ++seen;
    }
  }
  if (seen != natoms || static_cast<std::size_t>(natoms) != atoms_)
    throw std::runtime_error(fmt::format("{}: frame {} (step {}) holds {} atoms, the charge has {} (atoms lost?)", name_,
                                         frames_ + 1, step, seen, atoms_));
  ++frames_;
  return true;
}

std::vector<DumpAtom> read_liggghts_atoms(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open (LIGGGHTS did not write it?)");
  std::string line;
  std::int64_t count = -1;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0) {
      in >> count;
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.pop_back();
      if (line != "ITEM: ATOMS id type radius mass")
        throw std::runtime_error(fmt::format("{}: columns '{}' (expected 'id type radius mass')", path, line.substr(12)));
      break;
    }
  }
  if (count < 0) throw std::runtime_error(path + ": no 'ITEM: NUMBER OF ATOMS' (not a LIGGGHTS dump?)");
  std::vector<DumpAtom> atoms(static_cast<std::size_t>(count));
  std::vector<std::uint8_t> seen(atoms.size(), 0);
  for (std::int64_t k = 0; k < count; ++k) {
    std::int64_t id = 0;
    DumpAtom a;
    if (!(in >> id >> a.type >> a.radius_m >> a.mass_kg) || id < 1 || id > count || seen[static_cast<std::size_t>(id - 1)])
      throw std::runtime_error(fmt::format("{}: atom line {} is not 'id type radius mass' of a new id 1..{}", path, k + 1, count));
    atoms[static_cast<std::size_t>(id - 1)] = a;
    seen[static_cast<std::size_t>(id - 1)] = 1;
  }
  return atoms;
}

DrumTorque read_liggghts_drum_torque(const std::string& path, std::int64_t block_steps) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open (LIGGGHTS did not write the drum torque?)");
  DrumTorque t;
  double sum = 0.0;
  std::int64_t previous = -1, line_no = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::int64_t step = 0;
    double torque = 0.0;
    std::string rest;
    if (!(fields >> step >> torque) || (fields >> rest) || !std::isfinite(torque))
      throw std::runtime_error(fmt::format("{}:{}: '{}' is not 'step torque'", path, line_no, line));
    if (previous >= 0 && step != previous + block_steps)
      throw std::runtime_error(fmt::format("{}:{}: step {} after {} (blocks of {} steps expected)", path, line_no, step,
                                           previous, block_steps));
    previous = step;
    sum += torque;
    ++t.blocks;
  }
  if (t.blocks == 0) throw std::runtime_error(path + ": no torque lines (the recording was shorter than one block?)");
  t.mean_N_m = sum / static_cast<double>(t.blocks);
  t.steps = t.blocks * block_steps;
  return t;
}

ChargeAtoms charge_atoms(const MillConfig& cfg, const std::vector<DumpAtom>& atoms, const std::vector<int>& types) {
  ChargeAtoms c;
  const std::vector<InsertedKind> kinds = liggghts_insertion_order(cfg);
  std::size_t expected = 0;
  for (const auto& k : kinds) expected += k.count;
  if (atoms.size() != expected)
    throw std::runtime_error(fmt::format(
        "LIGGGHTS holds {} atoms, the mill file's charge is {}: the insertion did not place all of it (see "
        "log.liggghts: 'INFO: Particle insertion: inserted ...')",
        atoms.size(), expected));
  std::size_t i = 0;
  for (const auto& k : kinds)
    for (std::size_t n = 0; n < k.count; ++n, ++i) {
      const DumpAtom& a = atoms[i];
      const int type = static_cast<int>(std::find(types.begin(), types.end(), k.material) - types.begin()) + 1;
      // write_dump prints %g (6 digits): compare to that precision, then use the mill file's exact
      // diameter and the mass LIGGGHTS computes from it (density x volume).
      if (a.type != type || std::abs(2.0 * a.radius_m - k.diameter_m) > 1e-5 * k.diameter_m)
        throw std::runtime_error(fmt::format("LIGGGHTS atom {} has type {} and diameter {:.6g} m; expected one of the {} "
                                             "(type {}, {:.6g} m)",
                                             i + 1, a.type, 2.0 * a.radius_m, k.name, type, k.diameter_m));
      c.feed.push_back(k.size_class >= 0 ? 1 : 0);
      c.size_class.push_back(k.size_class);
      c.material.push_back(k.material);
      c.radius_m.push_back(0.5 * k.diameter_m);
      c.mass_kg.push_back(cfg.materials[static_cast<std::size_t>(k.material)].density_kg_m3 * std::numbers::pi / 6.0 *
                          k.diameter_m * k.diameter_m * k.diameter_m);
    }
  return c;
}

// ---- contact reconstruction ---------------------------------------------------------------------

namespace {

double normal_force(const ContactReconstructor::NormalLaw& law, double mstar, double rstar, double delta, double u) {
  if (delta <= 0.0) return 0.0;
  const double a = std::sqrt(rstar * delta);
  return 4.0 / 3.0 * law.youngs_star_Pa * a * delta + law.damping_factor * std::sqrt(2.0 * law.youngs_star_Pa * a * mstar) * u;
}

// The cubic Hermite interpolant of the overlap between two frames (overlap and its rate at both
// ends), at tau = s / H in [0, 1]: overlap and rate.
struct Hermite {
  double d0, u0, d1, u1, h;
  double delta(double t) const {
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * d0 + (t3 - 2 * t2 + t) * h * u0 + (-2 * t3 + 3 * t2) * d1 + (t3 - t2) * h * u1;
  }
  double rate(double t) const {
    const double t2 = t * t;
    return (6 * t2 - 6 * t) * d0 / h + (3 * t2 - 4 * t + 1) * u0 + (-6 * t2 + 6 * t) * d1 / h + (3 * t2 - 2 * t) * u1;
  }
  // d(rate)/dt.
  double acceleration(double t) const {
    return ((12 * t - 6) * d0 / h + (6 * t - 4) * u0 + (-12 * t + 6) * d1 / h + (6 * t - 2) * u1) / h;
  }
  // First tau in (0, 1] where the rate vanishes (the maximum overlap), or 1 if there is none.
  double first_stop() const {
    const double a = 6 * (d0 - d1) / h + 3 * u0 + 3 * u1, b = -6 * (d0 - d1) / h - 4 * u0 - 2 * u1, c = u0;
    double best = 1.0;
    auto consider = [&](double t) {
      if (t > 0.0 && t <= 1.0) best = std::min(best, t);
    };
    if (std::abs(a) < 1e-300) {
      if (b != 0.0) consider(-c / b);
    } else {
      const double disc = b * b - 4 * a * c;
      if (disc >= 0.0) {
        const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
        consider(q / a);
        if (q != 0.0) consider(c / q);
      }
    }
    return best;
  }
};

}  // namespace

OnsetSpeed onset_speed(const ContactReconstructor::NormalLaw& law, double mstar, double rstar, double delta, double u,
                       double max_back_s, double substep_s) {
  // Backwards in time along m* du/dt = -F_n(delta, u) (the normal law alone: gravity, friction and
  // further contacts are neglected over these few steps).
  double d = delta, v = u, t = 0.0;
  // 1. A first frame past the maximum (u <= 0): back in time with RK4 to the loading side, where
  //    the overlap is large and the force smooth.
  auto acc = [&](double dd, double vv) { return -normal_force(law, mstar, rstar, dd, vv) / mstar; };
  const int n = std::max(1, static_cast<int>(std::ceil(max_back_s / substep_s - 1e-9)));
  const double h = -max_back_s / n;
  for (int k = 0; k < 4 * n && v <= 0.0 && d > 0.0; ++k) {
    const double k1d = v, k1v = acc(d, v);
    const double k2d = v + 0.5 * h * k1v, k2v = acc(d + 0.5 * h * k1d, v + 0.5 * h * k1v);
    const double k3d = v + 0.5 * h * k2v, k3v = acc(d + 0.5 * h * k2d, v + 0.5 * h * k2v);
    const double k4d = v + h * k3v, k4v = acc(d + h * k3d, v + h * k3v);
    d += h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d);
    v += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    t -= h;
  }
  if (d <= 0.0 || v <= 0.0) return {std::max(v, 0.0), t};
  // 2. The loading side down to zero overlap, in s = delta^(1/4): the damping force grows as
  //    delta^(1/4), which no step in time resolves near delta = 0 (RK4 in t lost 6e-4 of the
  //    speed), while in s both terms are polynomials: du/ds = -(4 s^3 / (m* u)) F_n(s^4, u) =
  //    -(4 / m*) (4/3 Y* sqrt(R*) s^9 / u + c sqrt(2 Y* sqrt(R*) m*) s^4), and the time back
  //    dt/ds = -4 s^3 / u.
  const double a9 = 4.0 / mstar * 4.0 / 3.0 * law.youngs_star_Pa * std::sqrt(rstar);
  const double a4 = 4.0 / mstar * law.damping_factor * std::sqrt(2.0 * law.youngs_star_Pa * std::sqrt(rstar) * mstar);
  auto du = [&](double sv, double vv) { return -(a9 * std::pow(sv, 9) / vv + a4 * std::pow(sv, 4)); };
  auto dt = [&](double sv, double vv) { return -4.0 * sv * sv * sv / vv; };
  constexpr int kSteps = 64;
  const double s0 = std::sqrt(std::sqrt(d)), hs = -s0 / kSteps;
  double sv = s0;
  for (int k = 0; k < kSteps; ++k) {
    const double k1 = du(sv, v), l1 = dt(sv, v);
    const double k2 = du(sv + 0.5 * hs, v + 0.5 * hs * k1), l2 = dt(sv + 0.5 * hs, v + 0.5 * hs * k1);
    const double k3 = du(sv + 0.5 * hs, v + 0.5 * hs * k2), l3 = dt(sv + 0.5 * hs, v + 0.5 * hs * k2);
    const double k4 = du(sv + hs, v + hs * k3), l4 = dt(sv + hs, v + hs * k3);
    v += hs / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += hs / 6.0 * (l1 + 2 * l2 + 2 * l3 + l4);
    sv = s0 + hs * (k + 1);
  }
  return {v, t};
}

ContactReconstructor::ContactReconstructor(const MillConfig& cfg, ChargeAtoms atoms, double dt_s)
    : atoms_(std::move(atoms)),
      walls_(cfg.drum),
      dt_s_(dt_s),
      omega_rad_per_s_(2.0 * std::numbers::pi * cfg.drum.speed_rev_per_s),
      drum_material_(cfg.drum.material) {
  const std::size_t nm = cfg.materials.size();
  laws_.assign(nm, std::vector<NormalLaw>(nm));
  for (std::size_t a = 0; a < nm; ++a)
    for (std::size_t b = 0; b < nm; ++b) {
      if (!cfg.pair_defined[a][b]) continue;
      const auto& ma = cfg.materials[a];
      const auto& mb = cfg.materials[b];
      const PairConstants pc = make_pair_constants(ma.youngs_modulus_Pa, ma.poisson_ratio, mb.youngs_modulus_Pa,
                                                   mb.poisson_ratio, cfg.pair_table[a][b].restitution,
                                                   cfg.pair_table[a][b].friction, cfg.pair_table[a][b].rolling_friction);
      laws_[a][b] = {pc.normal.youngs_star_Pa, pc.damping.damping_factor};
    }
  facet_hint_.assign(atoms_.size(), -1);
  double rmax = 0.0;
  for (double r : atoms_.radius_m) rmax = std::max(rmax, r);
  cell_m_ = std::max(2.0 * rmax, 1e-12);
  const double margin = 0.02 * cfg.drum.diameter_m + cell_m_;
  const double radius = 0.5 * cfg.drum.diameter_m;
  lo_[0] = lo_[1] = -radius - margin;
  lo_[2] = -margin;
  const double extent[3] = {2 * (radius + margin), 2 * (radius + margin), cfg.drum.length_m + 2 * margin};
  for (int a = 0; a < 3; ++a) cells_[a] = std::max(1, static_cast<int>(extent[a] / cell_m_));
}

double ContactReconstructor::force_N(const Contact& c, double delta_m, double u_m_per_s) const {
  return normal_force(c.law, c.mstar, c.rstar, delta_m, u_m_per_s);
}

void ContactReconstructor::find_touches(const DumpFrame& f, double time_s) {
  touches_.clear();
  const std::size_t n = atoms_.size();
  // Cell list over all atoms; only contacts with a feed particle are looked for.
  const std::size_t ncell = static_cast<std::size_t>(cells_[0]) * cells_[1] * cells_[2];
  auto cell_of = [&](std::size_t i, int* c) {
    const double p[3] = {f.x[i], f.y[i], f.z[i]};
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(std::floor((p[a] - lo_[a]) / cell_m_)), 0, cells_[a] - 1);
  };
  auto flat = [&](const int* c) { return (static_cast<std::size_t>(c[2]) * cells_[1] + c[1]) * cells_[0] + c[0]; };
  cell_start_.assign(ncell + 1, 0);
  cell_atoms_.resize(n);
  std::vector<std::size_t> own(n);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    cell_of(i, c);
    own[i] = flat(c);
    ++cell_start_[own[i] + 1];
  }
  for (std::size_t k = 0; k < ncell; ++k) cell_start_[k + 1] += cell_start_[k];
  std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_atoms_[static_cast<std::size_t>(fill[own[i]]++)] = static_cast<std::int32_t>(i);

  const DrumPose pose = DrumWalls::pose(omega_rad_per_s_ * time_s);
  for (std::size_t i = 0; i < n; ++i) {
    if (!atoms_.feed[i]) continue;
    int c[3];
    cell_of(i, c);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int q[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
          if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= cells_[0] || q[1] >= cells_[1] || q[2] >= cells_[2]) continue;
          const std::size_t k = flat(q);
          for (std::int32_t s = cell_start_[k]; s < cell_start_[k + 1]; ++s) {
            const auto j = static_cast<std::size_t>(cell_atoms_[static_cast<std::size_t>(s)]);
            if (j == i || (atoms_.feed[j] && j < i)) continue;  // a feed pair once, from its lower id
            const double rx = f.x[i] - f.x[j], ry = f.y[i] - f.y[j], rz = f.z[i] - f.z[j];
            const double sum = atoms_.radius_m[i] + atoms_.radius_m[j];
            const double d2 = rx * rx + ry * ry + rz * rz;
            if (d2 >= sum * sum || d2 == 0.0) continue;
            const double dist = std::sqrt(d2), nx = rx / dist, ny = ry / dist, nz = rz / dist;
            const double wx = f.vx[i] - f.vx[j], wy = f.vy[i] - f.vy[j], wz = f.vz[i] - f.vz[j];
            const double vn = wx * nx + wy * ny + wz * nz;
            const double vt2 = std::max(0.0, wx * wx + wy * wy + wz * wz - vn * vn);
            touches_.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), sum - dist, -vn,
                                std::sqrt(vt2), nx, ny, nz, 0.0, 0.0, 0.0});
          }
        }
    walls_.touches(f.x[i], f.y[i], f.z[i], atoms_.radius_m[i], pose, facet_hint_[i],
                   [&](int /*slot*/, std::int32_t wall, const WallTouch& t) {
                     // The wall's surface velocity at the contact point: omega z x c.
                     const double sx = -omega_rad_per_s_ * t.cy, sy = omega_rad_per_s_ * t.cx;
                     const double wx = f.vx[i] - sx, wy = f.vy[i] - sy, wz = f.vz[i];
                     const double vn = wx * t.nx + wy * t.ny + wz * t.nz;
                     const double vt2 = std::max(0.0, wx * wx + wy * wy + wz * wz - vn * vn);
                     touches_.push_back(
                         {static_cast<std::int32_t>(i), wall, t.overlap_m, -vn, std::sqrt(vt2), t.nx, t.ny, t.nz, sx, sy, 0.0});
                   });
  }
}

void ContactReconstructor::onset(Contact& c, const Touch& t, double time_s) {
  const auto a = static_cast<std::size_t>(t.a);
  const bool wall = t.b < 0;
  const double ma = atoms_.mass_kg[a];
  const double mb = wall ? INFINITY : atoms_.mass_kg[static_cast<std::size_t>(t.b)];
  c.mstar = wall ? ma : ma * mb / (ma + mb);
  const double rb = wall ? INFINITY : atoms_.radius_m[static_cast<std::size_t>(t.b)];
  c.rstar = wall ? atoms_.radius_m[a] : atoms_.radius_m[a] * rb / (atoms_.radius_m[a] + rb);
  const int mat_b = wall ? drum_material_ : atoms_.material[static_cast<std::size_t>(t.b)];
  c.law = laws_[static_cast<std::size_t>(atoms_.material[a])][static_cast<std::size_t>(mat_b)];
  // The contact began after the previous frame: integrate back at most one frame interval.
  const double interval = frames_ > 1 ? static_cast<double>(last_step_ - prev_step_) * dt_s_ : dt_s_;
  const OnsetSpeed os = onset_speed(c.law, c.mstar, c.rstar, t.delta_m, t.u_m_per_s, interval, 0.25 * dt_s_);
  // The approach speed at contact start is the one of the last frame before it, along the contact
  // normal: up to one frame interval of the other forces (gravity: g H = 3e-5 m/s), but free of
  // LIGGGHTS' first step in contact, which kicks with the force of a whole step for the fraction of
  // it that was in contact (on the recorded head-on impact at 1 m/s the speed integrated back
  // along the exact law from the first frame in contact was 0.5 % low). The back-integration gives
  // the onset time, and the speed where the frame before approached no faster (a contact that
  // opened while separating).
  const double pvx = prev_vx_[a] - (wall ? t.wx : prev_vx_[static_cast<std::size_t>(t.b)]);
  const double pvy = prev_vy_[a] - (wall ? t.wy : prev_vy_[static_cast<std::size_t>(t.b)]);
  const double pvz = prev_vz_[a] - (wall ? t.wz : prev_vz_[static_cast<std::size_t>(t.b)]);
  const double u_before = -(pvx * t.nx + pvy * t.ny + pvz * t.nz);
  const double u0 = u_before > 0.0 ? u_before : std::max(0.0, os.u_onset_m_per_s);
  c.onset_time_s = time_s - os.back_s;
  c.last_time_s = time_s;
  c.delta_m = t.delta_m;
  c.u_m_per_s = t.u_m_per_s;
  // From zero overlap to the first frame the law's own energy identity gives the work exactly.
  const double head = 0.5 * c.mstar * (u0 * u0 - t.u_m_per_s * t.u_m_per_s);
  c.loading = t.u_m_per_s > 0.0;
  c.work_J = c.loading ? head : 0.5 * c.mstar * u0 * u0;  // first frame already past the maximum
  c.dissipated_J = std::max(0.0, head - hertz_elastic_energy_J(c.rstar, c.law.youngs_star_Pa, t.delta_m));
  c.peak_N = force_N(c, t.delta_m, t.u_m_per_s);
  auto record = [&](std::int32_t p, std::int32_t q) {
    Impact im;
    im.time_s = c.onset_time_s;
    im.particle = p;
    im.partner = q;
    im.partner_type = static_cast<std::int8_t>(
        q < 0 ? PartnerType::kWall : (atoms_.feed[static_cast<std::size_t>(q)] ? PartnerType::kFeed : PartnerType::kBall));
    im.size_class = atoms_.size_class[static_cast<std::size_t>(p)];
    im.diameter_m = 2.0 * atoms_.radius_m[static_cast<std::size_t>(p)];
    im.normal_speed_m_per_s = u0;
    im.tangential_speed_m_per_s = t.ut_m_per_s;
    im.reduced_mass_kg = c.mstar;
    const double mp = atoms_.mass_kg[static_cast<std::size_t>(p)];
    const double mq = q < 0 ? 0.0 : atoms_.mass_kg[static_cast<std::size_t>(q)];
    im.onset_J_per_kg = 0.5 * c.mstar * u0 * u0 / mp;
    im.onset_pfm_J_per_kg = q < 0 ? im.onset_J_per_kg : 0.5 * c.mstar * u0 * u0 / (mp + mq);
    // MUSEN's |v_rel|^2, from the translational velocities (the dump holds no spins).
    im.onset_musen_J_per_kg = c.mstar * (u0 * u0 + t.ut_m_per_s * t.ut_m_per_s) / mp;
    impacts_.push_back(im);
    return static_cast<std::int32_t>(impacts_.size() - 1);
  };
  c.record_a = record(t.a, t.b);
  if (!wall && atoms_.feed[static_cast<std::size_t>(t.b)]) c.record_b = record(t.b, t.a);
}

void ContactReconstructor::advance(Contact& c, const Touch& t, double interval_s) {
  // Along the cubic through both frames' overlaps and rates (Simpson's rule on 16 intervals):
  // the work up to the first maximum while loading, the viscous dissipation throughout.
  const Hermite hm{c.delta_m, c.u_m_per_s, t.delta_m, t.u_m_per_s, interval_s};
  const double stop = c.loading ? hm.first_stop() : 1.0;
  // LIGGGHTS (as the built-in engine) evaluates the damping with the half-step velocity
  // v(n - 1/2) = v(n) - dt/2 a(n), larger than the dumped full-step one while loading: without
  // that the work of the recorded head-on impact at 1 m/s came out 1.4 % low.
  auto applied_N = [&](double tau) {
    const double d = std::max(0.0, hm.delta(tau));
    return force_N(c, d, hm.rate(tau) - 0.5 * dt_s_ * hm.acceleration(tau));
  };
  constexpr int kSimpson = 16;
  auto integrate = [&](double t1, auto integrand) {
    double sum = 0.0;
    for (int k = 0; k <= kSimpson; ++k) {
      const double tau = t1 * k / kSimpson;
      const double w = (k == 0 || k == kSimpson) ? 1.0 : (k % 2 ? 4.0 : 2.0);
      sum += w * integrand(tau);
    }
    return sum * t1 * interval_s / (3.0 * kSimpson);
  };
  if (c.loading) {
    c.work_J += integrate(stop, [&](double tau) { return applied_N(tau) * hm.rate(tau); });
    if (stop < 1.0 || t.delta_m <= c.delta_m || t.u_m_per_s <= 0.0) c.loading = false;
  }
  // The damping part of the applied force times the rate: what the normal damping dissipates.
  c.dissipated_J += integrate(1.0, [&](double tau) {
    const double d = std::max(0.0, hm.delta(tau)), u = hm.rate(tau);
    return (applied_N(tau) - force_N(c, d, 0.0)) * u;
  });
  for (int k = 1; k <= 8; ++k) c.peak_N = std::max(c.peak_N, applied_N(k / 8.0));
  c.delta_m = t.delta_m;
  c.u_m_per_s = t.u_m_per_s;
}

void ContactReconstructor::close(const Contact& c, bool complete) {
  for (std::int32_t rec : {c.record_a, c.record_b}) {
    if (rec < 0) continue;
    Impact& im = impacts_[static_cast<std::size_t>(rec)];
    im.contact_work_J_per_kg = c.work_J / atoms_.mass_kg[static_cast<std::size_t>(im.particle)];
    im.dissipated_J = c.dissipated_J;
    im.duration_s = c.last_time_s - c.onset_time_s;
    im.peak_normal_force_N = c.peak_N;
    im.complete = complete ? 1 : 0;
  }
}

void ContactReconstructor::add_frame(const DumpFrame& f) {
  if (frames_ > 0 && f.step <= last_step_)
    throw std::runtime_error(fmt::format("trajectory frames out of order: step {} after {}", f.step, last_step_));
  const double time_s = static_cast<double>(f.step) * dt_s_;
  const double interval = frames_ > 0 ? static_cast<double>(f.step - last_step_) * dt_s_ : 0.0;
  if (frames_ == 0) first_step_ = f.step;
  prev_step_ = frames_ > 0 ? last_step_ : f.step;
  last_step_ = f.step;
  ++frames_;
  find_touches(f, time_s);
  if (frames_ == 1) prev_vx_ = f.vx, prev_vy_ = f.vy, prev_vz_ = f.vz;
  for (const Touch& t : touches_) {
    const std::uint64_t key = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(t.a)) << 32) |
                              static_cast<std::uint32_t>(t.b + 8);  // walls are -1..-4
    auto it = open_.find(key);
    if (it == open_.end()) {
      Contact c;
      c.a = t.a, c.b = t.b;
      c.seen = frames_;
      if (frames_ > 1)
        onset(c, t, time_s);
      else  // open before the window: tracked so that it is not taken for a new contact
        c.delta_m = t.delta_m, c.u_m_per_s = t.u_m_per_s;
      open_.emplace(key, c);
    } else {
      Contact& c = it->second;
      if (c.record_a >= 0) advance(c, t, interval);
      c.seen = frames_;
      c.last_time_s = time_s;
    }
  }
  prev_vx_ = f.vx, prev_vy_ = f.vy, prev_vz_ = f.vz;
  for (auto it = open_.begin(); it != open_.end();) {
    if (it->second.seen != frames_) {
      close(it->second, true);
      it = open_.erase(it);
    } else {
      ++it;
    }
  }
}

std::vector<Impact> ContactReconstructor::finish() {
  for (const auto& [key, c] : open_) close(c, false);
  open_.clear();
  // The built-in engine lists impacts by onset; keep that order.
  std::stable_sort(impacts_.begin(), impacts_.end(), [](const Impact& a, const Impact& b) { return a.time_s < b.time_s; });
  return std::move(impacts_);
}

}  // namespace millpbm::dem
