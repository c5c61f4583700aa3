#include "dem/liggghts_input.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "src/common/input_error.h"

namespace millpbm::dem {
namespace {

bool is_prime(std::uint64_t n) {
  if (n < 2) return false;
  for (std::uint64_t d = 2; d * d <= n; ++d)
    if (n % d == 0) return false;
  return true;
}

// LIGGGHTS wants every random seed to be a prime above 10000; the k-th seed of a run is the first
// prime after a number derived from the mill file's seed, so a seed gives one insertion.
std::uint64_t liggghts_seed(std::uint64_t seed, int k) {
  std::uint64_t n = 10007 + (seed % 1000003) * 1009 + static_cast<std::uint64_t>(k) * 100003;
  while (!is_prime(n)) ++n;
  return n;
}

[[noreturn]] void refuse(const MillConfig& cfg, const std::string& key, const std::string& why) {
  throw InputError(fmt::format("{}: key '{}': {} (--engine liggghts)", cfg.source_path, key, why));
}

// The part of the drum that insertion may fill: inside the facet planes (or the lifter tips) and
// inside the mill file's optional box and radius.
struct InsertionRegion {
  double radius_m, lo[3], hi[3];
};

InsertionRegion insertion_region(const MillConfig& cfg, const InsertionBox& box, double margin_m) {
  const double plane = 0.5 * cfg.drum.diameter_m * std::cos(std::numbers::pi / cfg.drum.facets);
  const double inner = cfg.drum.lifters.count > 0 ? 0.5 * cfg.drum.diameter_m - cfg.drum.lifters.height_m : plane;
  InsertionRegion r{std::min(inner, box.max_radius_m), {}, {}};
  const double box_lo[3] = {-r.radius_m, -r.radius_m, 0.0};
  const double box_hi[3] = {r.radius_m, r.radius_m, cfg.drum.length_m};
  for (int a = 0; a < 3; ++a) {
    r.lo[a] = std::max(box.lo_m[a], box_lo[a] - (a < 2 ? margin_m : 0.0));
    r.hi[a] = std::min(box.hi_m[a], box_hi[a] + (a < 2 ? margin_m : 0.0));
  }
  return r;
}

std::string g(double v) { return fmt::format("{:.9g}", v); }

}  // namespace

std::uint64_t liggghts_record_interval_steps(const TimeStepLimit& limit, double dt_s) {
  const double n = std::floor(limit.min_contact_time_s / (kFramesPerContact * dt_s));
  return n >= 1.0 ? static_cast<std::uint64_t>(n) : 1;
}

LiggghtsSchedule liggghts_schedule(const MillConfig& cfg, const TimeStepLimit& limit, double dt_s) {
  LiggghtsSchedule s;
  s.dt_s = dt_s;
  s.insertion_runs = (cfg.balls.count > 0 ? 1 : 0) + static_cast<int>(cfg.feed.size());
  const auto settle = static_cast<std::uint64_t>(std::llround(cfg.run.settle_s / dt_s));
  const auto inserts = static_cast<std::uint64_t>(s.insertion_runs);
  s.settle_steps = settle > inserts ? settle - inserts : 0;
  s.record_steps = static_cast<std::uint64_t>(std::llround(cfg.run.record_s / dt_s));
  s.record_every_steps = liggghts_record_interval_steps(limit, dt_s);
  // About one progress line per 10 ms of simulated time.
  s.thermo_every_steps = std::max<std::uint64_t>(1000, static_cast<std::uint64_t>(std::llround(0.01 / dt_s)));
  s.torque_every_steps = std::max<std::uint64_t>(1, s.record_steps / 1000);
  return s;
}

void check_liggghts_can_run(const MillConfig& cfg) {
  if (cfg.drum.facets < 3)
    refuse(cfg, "drum.facets", "LIGGGHTS sees the drum as an STL mesh: give a polygon of at least 3 facets, not 0");
  for (const auto& c : cfg.feed)
    if (!c.particle_diameters_m.empty())
      refuse(cfg, "feed.particle_diameters_m",
             "the LIGGGHTS engine inserts monosized classes only: give diameter_m and mass_fraction");
  if (cfg.run.vtk_interval_s > 0.0)
    refuse(cfg, "run.vtk_interval_s", "VTK frames are written by the built-in engine only; set 0");
  if (cfg.run.threads > 1) refuse(cfg, "run.threads", "LIGGGHTS runs on MPI ranks: use --ranks N, not OpenMP threads");
  if (cfg.run.checkpoint_interval_s && *cfg.run.checkpoint_interval_s > 0.0)
    refuse(cfg, "run.checkpoint_interval_s", "the LIGGGHTS engine writes no checkpoints; remove the key or set 0");
  if (cfg.feed.empty()) refuse(cfg, "feed", "the LIGGGHTS engine records impacts on feed particles: give a feed");
}

std::vector<InsertedKind> liggghts_insertion_order(const MillConfig& cfg) {
  std::vector<InsertedKind> kinds;
  for (std::size_t c = cfg.feed.size(); c-- > 0;)
    kinds.push_back({fmt::format("feed class {}", c + 1), cfg.feed_material, cfg.feed[c].diameter_m, cfg.feed[c].count,
                     static_cast<int>(c), &cfg.feed_box});
  if (cfg.balls.count > 0)
    kinds.push_back({"balls", cfg.ball_material, cfg.balls.diameter_m, cfg.balls.count, -1, &cfg.ball_box});
  std::stable_sort(kinds.begin(), kinds.end(),
                   [](const InsertedKind& a, const InsertedKind& b) { return a.diameter_m < b.diameter_m; });
  return kinds;
}

std::vector<int> liggghts_material_types(const MillConfig& cfg) {
  std::vector<int> used;
  auto add = [&](int m) {
    if (std::find(used.begin(), used.end(), m) == used.end()) used.push_back(m);
  };
  for (const auto& k : liggghts_insertion_order(cfg)) add(k.material);
  add(cfg.drum.material);
  return used;
}

std::string liggghts_input_script(const MillConfig& cfg, const LiggghtsSchedule& s) {
  const std::vector<int> types = liggghts_material_types(cfg);
  auto type_of = [&](int material) {
    return static_cast<int>(std::find(types.begin(), types.end(), material) - types.begin()) + 1;
  };
  const double radius = 0.5 * cfg.drum.diameter_m, length = cfg.drum.length_m;
  const double margin = 0.02 * cfg.drum.diameter_m;  // the box only has to hold the mesh
  double d_min = cfg.feed.back().diameter_m;
  for (const auto& c : cfg.feed) d_min = std::min(d_min, c.diameter_m);
  if (cfg.balls.count > 0) d_min = std::min(d_min, cfg.balls.diameter_m);
  const double skin = 0.5 * d_min;  // the built-in engine's Verlet skin (dem/README.md, Neighbours)
  const double period = cfg.drum.speed_rev_per_s > 0.0 ? 1.0 / cfg.drum.speed_rev_per_s : 0.0;

  std::string o;
  auto line = [&](const std::string& l) { o += l + "\n"; };
  line(fmt::format("# LIGGGHTS 3.8 input written by millpbm dem --engine liggghts from {}", cfg.source_path));
  line("# Contact model, time step, schedule and charge of the built-in engine (dem/README.md, LIGGGHTS engine).");
  line("units           si");
  line("atom_style      granular");
  line("atom_modify     map array");
  line("boundary        f f f");
  line("newton          off");
  line("communicate     single vel yes");
  line("processors      * * 1");
  line(fmt::format("region          domain block {} {} {} {} {} {} units box", g(-radius - margin), g(radius + margin),
                   g(-radius - margin), g(radius + margin), g(-margin), g(length + margin)));
  line(fmt::format("create_box      {} domain", types.size()));
  line(fmt::format("neighbor        {} bin", g(skin)));
  line("neigh_modify    delay 0");
  line("");
  // Materials: per type, and per pair of types as the mill file's [[interactions]].
  std::string types_comment = "# atom types:";
  for (std::size_t k = 0; k < types.size(); ++k)
    types_comment += fmt::format(" {} = {}", k + 1, cfg.materials[static_cast<std::size_t>(types[k])].name);
  line(types_comment);
  std::string youngs, poisson;
  for (int m : types) {
    youngs += fmt::format(" {}", g(cfg.materials[static_cast<std::size_t>(m)].youngs_modulus_Pa));
    poisson += fmt::format(" {}", g(cfg.materials[static_cast<std::size_t>(m)].poisson_ratio));
  }
  line(fmt::format("fix             m1 all property/global youngsModulus peratomtype{}", youngs));
  line(fmt::format("fix             m2 all property/global poissonsRatio peratomtype{}", poisson));
  auto pair_matrix = [&](const char* fix, const char* name, double Interaction::*field) {
    std::string l = fmt::format("fix             {} all property/global {} peratomtypepair {}", fix, name, types.size());
    for (int a : types)
      for (int b : types) l += fmt::format(" {}", g(cfg.interaction(a, b).*field));
    line(l);
  };
  pair_matrix("m3", "coefficientRestitution", &Interaction::restitution);
  pair_matrix("m4", "coefficientFriction", &Interaction::friction);
  pair_matrix("m5", "coefficientRollingFriction", &Interaction::rolling_friction);
  line("pair_style      gran model hertz tangential history rolling_friction epsd2");
  line("pair_coeff      * *");
  line(fmt::format("timestep        {}", g(s.dt_s)));
  line(fmt::format("fix             gravi all gravity {} vector 0.0 -1.0 0.0", g(cfg.gravity_m_s2)));
  line("");
  line(fmt::format("# drum: {} facets around, end walls{}, turning counter-clockwise about +z at {} rev/s",
                   cfg.drum.facets,
                   cfg.drum.lifters.count > 0 ? fmt::format(", {} lifters", cfg.drum.lifters.count) : std::string(),
                   g(cfg.drum.speed_rev_per_s)));
  // The stress module sums the force and the torque (about reference_point, on the axis) that the
  // particles exert on the mesh each step: the drum torque, from which the drum power follows.
  line(fmt::format("fix             cad all mesh/surface/stress file {} type {} stress on reference_point 0. 0. 0.",
                   kLiggghtsDrumMesh, type_of(cfg.drum.material)));
  line("fix             walls all wall/gran model hertz tangential history rolling_friction epsd2 mesh n_meshes 1 "
       "meshes cad");
  if (cfg.drum.speed_rev_per_s > 0.0)
    line(fmt::format("fix             rot all move/mesh mesh cad rotate origin 0. 0. 0. axis 0. 0. 1. period {}", g(period)));
  line("fix             integr all nve/sphere");
  line("compute         rke all erotate/sphere");
  line("thermo_style    custom step atoms ke c_rke cpu");
  line(fmt::format("thermo          {}", s.thermo_every_steps));
  line("thermo_modify   lost ignore norm no flush yes");  // progress through the pipe as it comes
  line("");
  // Insertion as the built-in engine does it: random, non-overlapping, at rest, inside the drum
  // (and the mill file's boxes), one kind after the other in liggghts_insertion_order, each
  // followed by `run 1`, so that it sees the particles already placed (two insertions in the same
  // step do not see each other) and the atom ids are contiguous per kind.
  line("# insertion: the smallest particles first (dem/liggghts_input.h says why); ids in that order");
  int seed_k = 0, region_k = 0;
  for (const InsertedKind& kind : liggghts_insertion_order(cfg)) {
    const InsertionRegion r = insertion_region(cfg, *kind.box, 0.0);
    const int k = ++region_k;
    line(fmt::format("# {}: {} of {} m", kind.name, kind.count, g(kind.diameter_m)));
    line(fmt::format("region          ins{}c cylinder z 0. 0. {} {} {} units box", k, g(r.radius_m), g(r.lo[2]), g(r.hi[2])));
    line(fmt::format("region          ins{}b block {} {} {} {} {} {} units box", k, g(r.lo[0]), g(r.hi[0]), g(r.lo[1]),
                     g(r.hi[1]), g(r.lo[2]), g(r.hi[2])));
    line(fmt::format("region          ins{} intersect 2 ins{}c ins{}b", k, k, k));
    line(fmt::format("fix             pts{} all particletemplate/sphere {} atom_type {} density constant {} radius "
                     "constant {}",
                     k, liggghts_seed(cfg.run.seed, seed_k++), type_of(kind.material),
                     g(cfg.materials[static_cast<std::size_t>(kind.material)].density_kg_m3), g(0.5 * kind.diameter_m)));
    line(fmt::format("fix             pdd{} all particledistribution/discrete {} 1 pts{} 1.0", k,
                     liggghts_seed(cfg.run.seed, seed_k++), k));
    // particles_in_region counts the atoms already in the region: add them.
    line(fmt::format("variable        n{} equal count(all,ins{})+{}", k, k, kind.count));
    line(fmt::format("fix             ins all insert/pack seed {} distributiontemplate pdd{} insert_every once "
                     "maxattempt 500 overlapcheck yes all_in yes particles_in_region ${{n{}}} region ins{}",
                     liggghts_seed(cfg.run.seed, seed_k++), k, k, k));
    line("run             1");
    line("unfix           ins");
  }
  line("print           \"MILLPBM inserted $(atoms) atoms\"");
  line("");
  line(fmt::format("# settle: {} s in all, the drum turning from t = 0", g(cfg.run.settle_s)));
  line("print           \"MILLPBM stage settle\"");
  if (s.settle_steps > 0) line(fmt::format("run             {}", s.settle_steps));
  line("");
  line(fmt::format("# record: {} s; trajectory every {} steps (dem/README.md says how the interval is chosen)",
                   g(cfg.run.record_s), s.record_every_steps));
  line(fmt::format("write_dump      all custom {} id type radius mass", kLiggghtsStaticFile));
  line(fmt::format("dump            traj all custom {} {} id x y z vx vy vz", s.record_every_steps, kLiggghtsTrajectory));
  // f_cad[6]: the z component of the mesh torque (components 4-6 of the stress module's vector).
  line(fmt::format("fix             torque all ave/time 1 {} {} f_cad[6] file {}", s.torque_every_steps,
                   s.torque_every_steps, kLiggghtsTorqueFile));
  line("print           \"MILLPBM stage record\"");
  line(fmt::format("run             {}", s.record_steps));
  line("unfix           torque");
  line("undump          traj");
  line("print           \"MILLPBM stage end atoms=$(atoms)\"");
  return o;
}

std::string liggghts_drum_stl(const MillConfig& cfg) {
  const double radius = 0.5 * cfg.drum.diameter_m, length = cfg.drum.length_m;
  const int n = cfg.drum.facets;
  constexpr int kSegmentsAlongZ = 2;  // fewer triangles run faster (the reference case measured 2.7x for 10)
  struct P {
    double x, y, z;
  };
  std::string o = "solid drum\n";
  auto facet = [&](P a, P b, P c) {
    const double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z, vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
    double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    nx /= len, ny /= len, nz /= len;
    o += fmt::format("  facet normal {:.9e} {:.9e} {:.9e}\n    outer loop\n", nx, ny, nz);
    for (const P& p : {a, b, c}) o += fmt::format("      vertex {:.9e} {:.9e} {:.9e}\n", p.x, p.y, p.z);
    o += "    endloop\n  endfacet\n";
  };
  auto ring = [&](int k, double z) {
    const double phi = 2.0 * std::numbers::pi * (k % n) / n;
    return P{radius * std::cos(phi), radius * std::sin(phi), z};
  };
  // Shell, normals towards the axis.
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < kSegmentsAlongZ; ++j) {
      const double za = length * j / kSegmentsAlongZ, zb = length * (j + 1) / kSegmentsAlongZ;
      const P a = ring(k, za), b = ring(k + 1, za), c = ring(k + 1, zb), d = ring(k, zb);
      facet(a, d, c);
      facet(a, c, b);
    }
  // End walls: fans around the axis, normals into the drum.
  for (int k = 0; k < n; ++k) {
    facet({0, 0, 0}, ring(k, 0), ring(k + 1, 0));
    facet({0, 0, length}, ring(k + 1, length), ring(k, length));
  }
  // Lifters: bar k at angle 2 pi k / count, radial extent [R - h, R], tangential |w| <= width / 2
  // (dem/drum_walls.h). Its inner face and two sides; the back lies behind the shell.
  const LifterConfig& l = cfg.drum.lifters;
  for (int k = 0; k < l.count; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / l.count, c = std::cos(phi), s = std::sin(phi);
    auto at = [&](double u, double w, double z) { return P{u * c - w * s, u * s + w * c, z}; };
    const double u0 = radius - l.height_m, u1 = radius, w = 0.5 * l.width_m;
    auto quad = [&](P a, P b, P cc, P d) {
      facet(a, b, cc);
      facet(a, cc, d);
    };
    quad(at(u0, -w, 0), at(u0, w, 0), at(u0, w, length), at(u0, -w, length));
    quad(at(u1, -w, 0), at(u0, -w, 0), at(u0, -w, length), at(u1, -w, length));
    quad(at(u0, w, 0), at(u1, w, 0), at(u1, w, length), at(u0, w, length));
  }
  o += "endsolid drum\n";
  return o;
}

}  // namespace millpbm::dem
