// A whole DEM mill run as `millpbm dem` performs it: validate, insert, settle, record, write
// spectra.h5 (+ VTK files and the final checkpoint), and report. The CLI is a thin shell over
// this.
//
// Outputs survive faults: the set (spectra.h5, checkpoint_final.bin, vtk/) is written into a
// staging folder beside DIR and moved into place at the end (millpbm::OutputSet), so an
// interrupted or failed run leaves DIR as it was, and a rerun leaves no file of an earlier run.
// During the run a checkpoint is written every run.checkpoint_every_s() of simulated time to
// DIR.checkpoint.bin (side_checkpoint_path), beside DIR, atomically: after an interruption
// `millpbm dem MILL --out DIR --restart DIR.checkpoint.bin` continues from it. A run that ends
// normally removes it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "dem/mill_config.h"
#include "dem/timestep.h"

namespace millpbm::dem {

struct MillRunOptions {
  std::string out_dir;       // spectra.h5, checkpoint_final.bin, vtk/ go here
  std::string restart_file;  // empty = fresh start; else continue from this checkpoint
  bool quiet = false;
  bool force = false;  // replace another command's file of the same name in out_dir (--force)
  // Progress and summary lines go here (stdout by default).
  std::function<void(const std::string&)> print;
};

// One progress or summary line of a run: to `print` when given, else to stdout (flushed, so that a
// study or a pipe sees it at once); nothing when `quiet`. Shared by both engines' runners.
void say_line(bool quiet, const std::function<void(const std::string&)>& print, const std::string& line);

struct MillRunSummary {
  TimeStepLimit limit;
  double dt_s = 0.0;
  std::size_t particles = 0, feed_particles = 0;
  std::uint64_t steps = 0;  // steps taken by this process
  double wall_s = 0.0;
  double particle_steps_per_s = 0.0;
  std::size_t impacts = 0;
  double power_W = 0.0, dissipation_W = 0.0, torque_N_m = 0.0, balance_relative = 0.0;
  double memory_bytes_per_particle = 0.0;
  double max_escape_m = 0.0;
};

// Everything that can be checked before anything is written: the mill file, the time step and the
// insertion. Throws InputError.
struct PreparedRun {
  MillConfig config;
  TimeStepLimit limit;
  double dt_s = 0.0;
};
PreparedRun prepare_mill_run(const std::string& mill_file);

// The periodic checkpoint of a run into `out_dir`: the folder's absolute path + ".checkpoint.bin".
std::filesystem::path side_checkpoint_path(const std::string& out_dir);

// Runs the schedule and writes the outputs (see above); nothing under out_dir changes before the
// end of the run.
MillRunSummary run_mill(const PreparedRun& run, const MillRunOptions& options);

}  // namespace millpbm::dem
