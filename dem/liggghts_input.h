// The LIGGGHTS engine's input: a mill file turned into a LIGGGHTS 3.8 input script and the drum's
// STL mesh (dem/README.md, "LIGGGHTS engine"). The script uses the contact model of the built-in
// engine (`gran model hertz tangential history rolling_friction epsd2`, for the wall mesh too), the
// same time step, schedule and charge, and records a binary per-atom trajectory every
// `record_every_steps` steps, from which dem/liggghts_dump.h rebuilds the impacts.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dem/mill_config.h"
#include "dem/timestep.h"

namespace millpbm::dem {

// Frames per Hertz contact: the trajectory is dumped often enough that the shortest contact of the
// mill (t_c of dem/timestep.h, at the largest expected impact speed) spans this many frames, i.e.
// about 5 in its loading phase. Fewer frames lose the contact work's tail (the LIGGGHTS reference
// case: 2 loading frames gave p99.9 +22 %, 5 agreed within 0.25 % with every step).
inline constexpr double kFramesPerContact = 10.0;

// What the script does, in steps of dt.
struct LiggghtsSchedule {
  double dt_s = 0.0;
  int insertion_runs = 0;            // one `run 1` per insertion (liggghts_insertion_order)
  std::uint64_t settle_steps = 0;    // after the insertion runs; insertion + settle = settle_s / dt
  std::uint64_t record_steps = 0;    // record_s / dt
  std::uint64_t record_every_steps = 1;  // trajectory dump interval
  std::uint64_t thermo_every_steps = 1;  // progress lines of LIGGGHTS
  // Block length of the drum torque's averages (`fix ave/time`) over the recording: about 1000
  // blocks, so that the partial blocks at the two ends of the window, which ave/time leaves out,
  // are at most 0.2 % of it.
  std::uint64_t torque_every_steps = 1;
};

// The dump interval for a mill: floor(t_c / (kFramesPerContact dt)), at least 1.
std::uint64_t liggghts_record_interval_steps(const TimeStepLimit& limit, double dt_s);
LiggghtsSchedule liggghts_schedule(const MillConfig& cfg, const TimeStepLimit& limit, double dt_s);

// Throws InputError naming the first key of the mill file that the LIGGGHTS engine cannot honour
// (an exact cylinder, per-particle feed diameters, VTK frames, OpenMP threads, periodic
// checkpoints).
void check_liggghts_can_run(const MillConfig& cfg);

// One insertion of the charge: the balls or one feed class.
struct InsertedKind {
  std::string name;  // "balls", "feed class 1", ...
  int material = 0;
  double diameter_m = 0.0;
  std::size_t count = 0;
  int size_class = -1;  // 0-based feed class, -1 for the balls
  const InsertionBox* box = nullptr;
};
// The order of the insertions, which is also the order of the atom ids: the smallest particles
// first (finest feed class, ..., balls). insert/pack's overlap check bins the atoms already placed
// by the radius of the particles it inserts, so it misses larger atoms placed before (feed put
// inside balls, measured: 36 overlaps of up to 1.2 mm in the lab mill with balls first); smaller
// ones it sees.
std::vector<InsertedKind> liggghts_insertion_order(const MillConfig& cfg);

// LIGGGHTS atom types: one per material used by the charge or the drum, in the order of first use
// in the insertion order, then the drum's (LIGGGHTS refuses a charge whose atoms do not start at
// type 1). types[k] is the material index of type k + 1.
std::vector<int> liggghts_material_types(const MillConfig& cfg);

// Names of the files the script reads and writes, relative to the folder it runs in.
inline constexpr const char* kLiggghtsScript = "in.liggghts";
inline constexpr const char* kLiggghtsDrumMesh = "drum.stl";
inline constexpr const char* kLiggghtsStaticFile = "static.txt";  // id type radius mass, at recording start
inline constexpr const char* kLiggghtsTrajectory = "traj.bin";    // binary dump: id x y z vx vy vz
inline constexpr const char* kLiggghtsLog = "log.liggghts";
// The drum torque over the recording: `fix ave/time` block means of the z torque of the particles on
// the drum mesh about its axis (`fix mesh/surface/stress`), "step torque" per line.
inline constexpr const char* kLiggghtsTorqueFile = "drum_torque.txt";

// The input script (text) for `cfg` with `schedule`.
std::string liggghts_input_script(const MillConfig& cfg, const LiggghtsSchedule& schedule);
// The drum as an ASCII STL: the n-gon shell (vertex k at angle 2 pi k / n on D/2, 2 segments along
// z), the end walls as triangle fans and each lifter bar's three inner faces, in the drum's pose at
// t = 0 (the geometry of dem/drum_walls.h).
std::string liggghts_drum_stl(const MillConfig& cfg);

}  // namespace millpbm::dem
