// Reading LIGGGHTS' recording and rebuilding the impacts from it (dem/README.md, "LIGGGHTS engine"):
// the binary per-atom dump `id x y z vx vy vz` (LIGGGHTS 3.8 DumpCustom::header_binary layout), the
// `write_dump ... id type radius mass` text file of the charge, and ContactReconstructor, which
// finds every contact of a feed particle with a ball, another feed particle or a wall frame by frame
// and turns it into the built-in engine's impact record (src/spectra/impact.h): the onset speed
// integrated back to zero overlap with the Hertz law, and the contact work of the loading phase
// integrated along the cubic through the frames' overlaps and approach speeds.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <unordered_map>
#include <vector>

#include "dem/drum_walls.h"
#include "src/spectra/impact.h"
#include "dem/mill_config.h"

namespace millpbm::dem {

// One trajectory frame, indexed by atom id - 1.
struct DumpFrame {
  std::int64_t step = 0;
  std::vector<double> x, y, z, vx, vy, vz;
};

// Reads frames one by one from a stream (a file, or the FIFO LIGGGHTS writes into). Throws
// std::runtime_error naming `name` on a frame that is not the expected dump.
class BinaryDumpReader {
 public:
  BinaryDumpReader(std::FILE* stream, std::string name, std::size_t atoms);
  // False at the end of the stream (between frames).
  bool next(DumpFrame& frame);
  std::int64_t frames_read() const { return frames_; }

 private:
  void read_exactly(void* dst, std::size_t bytes, const char* what);
  std::FILE* stream_;
  std::string name_;
  std::size_t atoms_;
  std::int64_t frames_ = 0;
  std::vector<double> chunk_;
};

// One atom of the `write_dump all custom FILE id type radius mass` file.
struct DumpAtom {
  int type = 0;
  double radius_m = 0.0, mass_kg = 0.0;
};
// Indexed by id - 1. Throws std::runtime_error naming the file.
std::vector<DumpAtom> read_liggghts_atoms(const std::string& path);

// The drum torque file of the recording (dem/liggghts_input.h, kLiggghtsTorqueFile): `fix ave/time`
// block means of the torque of the particles on the drum mesh about its axis, one "step torque" line
// per block of `block_steps` steps, after two '#' header lines.
struct DrumTorque {
  double mean_N_m = 0.0;       // mean over the blocks' steps (the particles' torque on the drum)
  std::int64_t blocks = 0;     // full blocks in the file
  std::int64_t steps = 0;      // blocks * block_steps: the steps the mean covers
};
// Throws std::runtime_error naming the file for a missing file, a malformed line, or steps that are
// not increasing by block_steps.
DrumTorque read_liggghts_drum_torque(const std::string& path, std::int64_t block_steps);

// Who each atom is, checked against the mill file: ids 1..N_balls are the balls, then each feed
// class in order (the insertion order of dem/liggghts_input.h).
struct ChargeAtoms {
  std::vector<std::uint8_t> feed;
  std::vector<std::int32_t> size_class;  // -1 for balls
  std::vector<std::int32_t> material;
  std::vector<double> radius_m, mass_kg;
  std::size_t size() const { return feed.size(); }
};
// Throws std::runtime_error when the atoms are not the mill file's charge (a count, a radius or a
// type that differs: LIGGGHTS could not insert all of it).
ChargeAtoms charge_atoms(const MillConfig& cfg, const std::vector<DumpAtom>& atoms, const std::vector<int>& types);

class ContactReconstructor {
 public:
  ContactReconstructor(const MillConfig& cfg, ChargeAtoms atoms, double dt_s);

  // The next frame of the recording. Contacts present in the first frame were open before the
  // window and give no record (as in the built-in engine).
  void add_frame(const DumpFrame& frame);
  // Ends the window: contacts still open keep their partial values with complete = 0.
  std::vector<Impact> finish();

  std::int64_t frames() const { return frames_; }
  // Time between the first and the last frame.
  double window_s() const { return frames_ > 1 ? static_cast<double>(last_step_ - first_step_) * dt_s_ : 0.0; }
  std::size_t impacts_so_far() const { return impacts_.size(); }
  std::size_t open_contacts() const { return open_.size(); }
  const ChargeAtoms& atoms() const { return atoms_; }

  // The normal law of one material pair: F_n = 4/3 Y* sqrt(R* d) d + c sqrt(2 Y* sqrt(R* d) m*) u
  // (u = d(delta)/dt > 0 approaching), with c = -2 sqrt(5/6) beta (dem/contact_damping.h).
  struct NormalLaw {
    double youngs_star_Pa = 0.0, damping_factor = 0.0;
  };

 private:
  struct Contact {
    std::int32_t a = 0, b = 0;  // a is a feed particle; b a particle or a kWall* id
    std::int32_t record_a = -1, record_b = -1;
    std::int64_t seen = 0;  // frame counter at the last frame in contact
    bool loading = false;
    double mstar = 0.0, rstar = 0.0;
    NormalLaw law;
    double delta_m = 0.0, u_m_per_s = 0.0;  // at the last frame
    double work_J = 0.0, dissipated_J = 0.0, peak_N = 0.0, onset_time_s = 0.0, last_time_s = 0.0;
  };
  struct Touch {
    std::int32_t a, b;
    double delta_m, u_m_per_s, ut_m_per_s;
    double nx, ny, nz;     // unit normal from b into a
    double wx, wy, wz;     // the wall's surface velocity at the contact point (0 for particles)
  };
  void find_touches(const DumpFrame& f, double time_s);
  void onset(Contact& c, const Touch& t, double time_s);
  void advance(Contact& c, const Touch& t, double interval_s);
  void close(const Contact& c, bool complete);
  double force_N(const Contact& c, double delta_m, double u_m_per_s) const;

  ChargeAtoms atoms_;
  DrumWalls walls_;
  double dt_s_, omega_rad_per_s_;
  std::vector<std::vector<NormalLaw>> laws_;  // by material pair
  int drum_material_;
  std::int64_t frames_ = 0, first_step_ = 0, last_step_ = 0, prev_step_ = 0;
  std::vector<std::int32_t> facet_hint_;
  std::vector<double> prev_vx_, prev_vy_, prev_vz_;  // the velocities of the previous frame
  std::vector<Touch> touches_;
  std::unordered_map<std::uint64_t, Contact> open_;
  std::vector<Impact> impacts_;
  // Cell list of the frame.
  double cell_m_ = 0.0, lo_[3] = {0, 0, 0};
  int cells_[3] = {1, 1, 1};
  std::vector<std::int32_t> cell_start_, cell_atoms_;
};

// Approach speed at zero overlap of a contact seen at overlap delta with approach speed u, integrated
// back in time along m* du/dt = -F_n (the normal law alone) for at most max_back_s; also returns the
// time integrated back.
struct OnsetSpeed {
  double u_onset_m_per_s, back_s;
};
OnsetSpeed onset_speed(const ContactReconstructor::NormalLaw& law, double mstar_kg, double rstar_m, double delta_m,
                       double u_m_per_s, double max_back_s, double substep_s);

}  // namespace millpbm::dem
