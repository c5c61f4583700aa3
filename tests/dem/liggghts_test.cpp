// The LIGGGHTS engine's parts that need no LIGGGHTS: the input script for the lab mill against a
// reviewed golden file, the drum mesh against the built-in geometry, the refusal of keys LIGGGHTS
// cannot honour, the binary dump reader and the contact reconstruction on a dump that LIGGGHTS
// recorded (tests/dem/liggghts/README.md), and the onset back-integration against the exact law.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "dem/contact_model.h"
#include "dem/liggghts_dump.h"
#include "dem/liggghts_input.h"
#include "dem/mill_run.h"
#include "src/spectra/spectra.h"
#include "src/common/input_error.h"

namespace millpbm::dem {
namespace {

const std::string kSource = MILLPBM_SOURCE_DIR;
const std::string kLabMill = kSource + "/datasets/mills/lab_mill.toml";
const std::string kDumpDir = kSource + "/tests/dem/liggghts";

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The tokens of a LIGGGHTS script, comments left out (LIGGGHTS ignores everything after '#').
std::vector<std::string> script_tokens(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string w;
    while (words >> w) out.push_back(w);
  }
  return out;
}

TEST(LiggghtsInput, LabMillScriptMatchesTheReviewedGoldenFileTokenByToken) {
  const PreparedRun run = prepare_mill_run(kLabMill);
  const LiggghtsSchedule s = liggghts_schedule(run.config, run.limit, run.dt_s);
  // The dump interval from the Hertz time of the lab mill (t_c = 3.57e-5 s at dt = 1.5e-6 s):
  // floor(23.8 / 10) = 2 steps.
  EXPECT_EQ(s.record_every_steps, 2u);
  EXPECT_EQ(s.insertion_runs, 2);
  EXPECT_EQ(s.settle_steps + 2, 333333u);  // 0.5 s, the insertion runs included
  EXPECT_EQ(s.record_steps, 666667u);
  const auto got = script_tokens(liggghts_input_script(run.config, s));
  const auto want = script_tokens(read_text(kSource + "/tests/dem/liggghts/lab_mill.in.golden"));
  ASSERT_FALSE(want.empty());
  for (std::size_t k = 0; k < std::min(got.size(), want.size()); ++k)
    ASSERT_EQ(got[k], want[k]) << "token " << k;
  EXPECT_EQ(got.size(), want.size());
}

TEST(LiggghtsInput, DrumMeshHasTheBuiltinEnginesPolygonAndEndWalls) {
  const MillConfig cfg = load_mill_config(kLabMill);
  const std::string stl = liggghts_drum_stl(cfg);
  std::istringstream in(stl);
  std::string w;
  int facets = 0, shell = 0, caps = 0;
  std::vector<double> v;
  const double plane = 0.05 * std::cos(std::numbers::pi / 64);
  while (in >> w) {
    if (w == "facet") ++facets;
    if (w == "vertex") {
      double x, y, z;
      in >> x >> y >> z;
      v.insert(v.end(), {x, y, z});
      if (v.size() == 9) {
        const bool cap = std::abs(v[2] - v[5]) < 1e-12 && std::abs(v[2] - v[8]) < 1e-12;
        if (cap) {
          ++caps;
          EXPECT_TRUE(std::abs(v[2]) < 1e-12 || std::abs(v[2] - 0.05) < 1e-12);
        } else {
          ++shell;
          // A shell triangle lies in a facet plane 0.049940 m from the axis (dem/drum_walls.h):
          // its centroid's distance, as the mid-edge of a chord, is within the chord's sagitta.
          const double cx = (v[0] + v[3] + v[6]) / 3, cy = (v[1] + v[4] + v[7]) / 3;
          const double r = std::hypot(cx, cy);
          EXPECT_GT(r, plane - 1e-6);
          EXPECT_LT(r, 0.05);
          // The STL holds 10 significant digits (%.9e): 0.05 m to 5e-12 m per coordinate.
          for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::hypot(v[3 * k], v[3 * k + 1]), 0.05, 1e-11);
        }
        v.clear();
      }
    }
  }
  EXPECT_EQ(facets, 64 * 2 * 2 + 2 * 64);  // 2 segments along z, 2 triangles each; two fans
  EXPECT_EQ(shell, 256);
  EXPECT_EQ(caps, 128);
}

TEST(LiggghtsInput, LiftersBecomeThreeFacesEach) {
  std::string text = read_text(kLabMill);
  text.replace(text.find("facets = 64"), 11, "facets = 64\n[drum.lifters]\ncount = 4\nheight_m = 0.005\nwidth_m = 0.004");
  const MillConfig cfg = parse_mill_config(text, "lifters.toml");
  std::istringstream in(liggghts_drum_stl(cfg));
  std::string w;
  int facets = 0;
  while (in >> w) facets += w == "facet";
  EXPECT_EQ(facets, 384 + 4 * 6);
}

TEST(LiggghtsInput, RefusesKeysLiggghtsCannotHonourNamingThem) {
  const std::string text = read_text(kLabMill);
  auto refused = [&](const std::string& from, const std::string& to, const std::string& key) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    const MillConfig cfg = parse_mill_config(t, "m.toml");
    try {
      check_liggghts_can_run(cfg);
      ADD_FAILURE() << key << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("m.toml"), std::string::npos) << e.what();
    }
  };
  refused("facets = 64", "facets = 0", "drum.facets");
  refused("seed = 1", "seed = 1\nvtk_interval_s = 0.1", "run.vtk_interval_s");
  refused("seed = 1", "seed = 1\nthreads = 2", "run.threads");
  refused("seed = 1", "seed = 1\ncheckpoint_interval_s = 0.1", "run.checkpoint_interval_s");
  EXPECT_NO_THROW(check_liggghts_can_run(load_mill_config(kLabMill)));
}

TEST(SpectraEngine, EngineAndPowerAttributesRoundTripAndOlderFilesReadAsBuiltin) {
  Spectra s;
  s.engine = "liggghts";
  s.window_s = 0.1;
  s.dt_s = 1.5e-6;
  s.bin_edges_J_per_kg = {1e-8, 1e-4, 1.0};
  s.classes.resize(1);
  s.classes[0].onset_histogram.assign(6, 0);
  s.classes[0].work_histogram.assign(6, 0);
  const std::string path = ::testing::TempDir() + "/engine_attribute.h5";
  // What the LIGGGHTS engine does not measure is NaN (never a 0 that reads as a measurement), and
  // how the power was measured travels with it.
  s.drum_work_J = 0.5;
  s.dissipated_J = s.mechanical_energy_change_J = std::numeric_limits<double>::quiet_NaN();
  s.drum_speed_rad_per_s = 10.0;
  s.power_method = "liggghts: torque of the particles on the drum mesh";
  write_spectra_h5(s, path);
  const Spectra r = read_spectra_h5_in_process(path);
  EXPECT_EQ(r.engine, "liggghts");
  EXPECT_EQ(r.power_method, s.power_method);
  EXPECT_DOUBLE_EQ(r.power_W(), 5.0);
  EXPECT_DOUBLE_EQ(r.torque_N_m(), 0.5);
  EXPECT_TRUE(std::isnan(r.dissipated_J));
  std::remove(path.c_str());
  // Written by the built-in engine before the attribute existed.
  EXPECT_EQ(read_spectra_h5_in_process(kSource + "/tests/fuzz/corpus/spectra/two_classes.h5").engine, "builtin");
}

// ---- the recorded dump ---------------------------------------------------------------------------

// The mill of the two-particle case: the lab mill's drum and glass, two feed particles, no balls.
MillConfig two_particle_mill() {
  std::string text = read_text(kLabMill);
  text = text.substr(0, text.find("[balls]")) +
         "[feed]\nmaterial = \"glass\"\ndiameter_m = [0.001]\nmass_fraction = [1.0]\ncount = 2\n"
         "[run]\ndt_s = 1.5e-6\ngravity_m_s2 = 0\n";
  text.replace(text.find("speed_fraction_critical = 0.70"), 30, "speed_rpm = 0");
  return parse_mill_config(text, "two_particle.toml");
}

struct Recorded {
  std::vector<Impact> impacts;
  std::int64_t frames = 0;
  double window_s = 0.0;
};

Recorded reconstruct_two_particle_dump() {
  const MillConfig cfg = two_particle_mill();
  ChargeAtoms atoms = charge_atoms(cfg, read_liggghts_atoms(kDumpDir + "/static.txt"), liggghts_material_types(cfg));
  ContactReconstructor rec(cfg, std::move(atoms), 1.5e-6);
  std::FILE* f = std::fopen((kDumpDir + "/traj.bin").c_str(), "rb");
  EXPECT_NE(f, nullptr);
  Recorded r;
  if (!f) return r;
  BinaryDumpReader reader(f, "traj.bin", 2);
  DumpFrame frame;
  std::int64_t expected_step = 0;
  while (reader.next(frame)) {
    EXPECT_EQ(frame.step, expected_step);
    expected_step += 2;
    rec.add_frame(frame);
  }
  std::fclose(f);
  r.frames = rec.frames();
  r.window_s = rec.window_s();
  r.impacts = rec.finish();
  return r;
}

TEST(LiggghtsDump, ReadsEveryFrameOfTheRecordedDump) {
  const MillConfig cfg = two_particle_mill();
  const auto atoms = read_liggghts_atoms(kDumpDir + "/static.txt");
  ASSERT_EQ(atoms.size(), 2u);
  EXPECT_EQ(atoms[0].type, 1);
  EXPECT_DOUBLE_EQ(atoms[1].radius_m, 0.0005);
  std::FILE* f = std::fopen((kDumpDir + "/traj.bin").c_str(), "rb");
  ASSERT_NE(f, nullptr);
  BinaryDumpReader reader(f, "traj.bin", 2);
  DumpFrame frame;
  ASSERT_TRUE(reader.next(frame));
  // The first frame is the state that two_particle.in created.
  EXPECT_EQ(frame.step, 0);
  EXPECT_DOUBLE_EQ(frame.x[0], -0.00055617);
  EXPECT_DOUBLE_EQ(frame.vx[0], 0.5);
  EXPECT_DOUBLE_EQ(frame.vx[1], -0.5);
  EXPECT_DOUBLE_EQ(frame.z[1], 0.025);
  while (reader.next(frame)) {
  }
  std::fclose(f);
  EXPECT_EQ(reader.frames_read(), 101);
  EXPECT_EQ(frame.step, 200);
}

TEST(LiggghtsDump, TruncatedDumpIsRefusedNamingIt) {
  const std::string bytes = read_text(kDumpDir + "/traj.bin");
  std::FILE* f = std::tmpfile();
  std::fwrite(bytes.data(), 1, bytes.size() - 5, f);
  std::rewind(f);
  BinaryDumpReader reader(f, "cut.bin", 2);
  DumpFrame frame;
  try {
    while (reader.next(frame)) {
    }
    ADD_FAILURE() << "a truncated dump was read to the end";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cut.bin"), std::string::npos) << e.what();
  }
  std::fclose(f);
}

// The drum torque as the engine measures it (fix mesh/surface/stress, fix ave/time), recorded by
// LIGGGHTS on a sphere at rest on a plate (tests/dem/liggghts/resting_sphere.in): the particle
// presses on the mesh with m g at x = 0.02 m, so the z torque on the mesh is exactly -m g x (the sign
// that makes a drum lifting its charge on the +x side, counter-clockwise, draw positive power).
TEST(LiggghtsDump, DrumTorqueOfARestingSphereIsMinusMgX) {
  const DrumTorque t = read_liggghts_drum_torque(kDumpDir + "/resting_sphere_torque.txt", 100);
  EXPECT_EQ(t.blocks, 10);
  EXPECT_EQ(t.steps, 1000);
  const double mass_kg = 2500.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(0.0005, 3);
  const double expected_N_m = -mass_kg * 9.81 * 0.02;
  EXPECT_NEAR(t.mean_N_m / expected_N_m, 1.0, 1e-5);  // the file's 6 significant digits
}

TEST(LiggghtsDump, MalformedTorqueFileIsRefusedNamingFileAndLine) {
  const std::string path = testing::TempDir() + "/bad_torque.txt";
  auto refused = [&](const std::string& text, const std::string& what) {
    std::ofstream(path) << text;
    try {
      read_liggghts_drum_torque(path, 100);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + what), std::string::npos) << e.what();
    }
  };
  refused("# Time-averaged data\n# TimeStep f_cad[6]\n100 -1.0\n200 x\n", ":4:");
  refused("# Time-averaged data\n# TimeStep f_cad[6]\n100 -1.0\n300 -1.0\n", ":4: step 300 after 100");
  refused("# Time-averaged data\n# TimeStep f_cad[6]\n100 -1.0 2.0\n", ":3:");
  refused("# Time-averaged data\n# TimeStep f_cad[6]\n", ": no torque lines");
  refused("100 nan\n", ":1:");
  EXPECT_THROW(read_liggghts_drum_torque(path + ".absent", 100), std::runtime_error);
}

TEST(LiggghtsDump, HeadOnImpactGivesTheExactOnsetEnergyAndContactWork) {
  const Recorded r = reconstruct_two_particle_dump();
  EXPECT_EQ(r.frames, 101);
  EXPECT_NEAR(r.window_s, 200 * 1.5e-6, 1e-15);
  // One contact between two feed particles: one record for each.
  ASSERT_EQ(r.impacts.size(), 2u);
  const double m = 2500 * std::numbers::pi / 6 * 1e-9, mstar = 0.5 * m, v = 1.0;
  // The exact values: 1/2 m* v^2 / m_p at the approach speed of the free flight, and the same for
  // the loading work of an isolated impact (the normal force removes all of 1/2 m* v^2 by the
  // maximum overlap, docs/science.md §5).
  const double exact = 0.5 * mstar * v * v / m;
  // The contact began 74.89 steps in (the surfaces were 0.11234 mm apart at 1.0 m/s).
  const double onset_time = 0.00011234 / v;
  for (const Impact& im : r.impacts) {
    EXPECT_EQ(im.partner_type, static_cast<std::int8_t>(PartnerType::kFeed));
    EXPECT_EQ(im.complete, 1);
    EXPECT_DOUBLE_EQ(im.reduced_mass_kg, mstar);
    // The onset: the approach speed of the last frame before the contact, the free flight's
    // 1.0 m/s to round-off (no other force acts in this case).
    EXPECT_NEAR(im.normal_speed_m_per_s, v, 1e-12);
    EXPECT_NEAR(im.onset_J_per_kg, exact, 1e-12);
    EXPECT_NEAR(im.time_s, onset_time, 0.05 * 1.5e-6);
    // The work: the head (pre-contact speed to the first frame in contact) is the kinetic energy
    // LIGGGHTS' own force took, exactly; from there on the force is the law's with LIGGGHTS'
    // half-step damping velocity emulated to first order in dt along the cubic through the frames,
    // which leaves O((dt / t_load)^2) = (1 / 12.6)^2 = 0.6 % (the maximum comes 12.6 steps after the
    // onset): 1 %. (Without the half-step emulation: -1.4 %.)
    EXPECT_NEAR(im.contact_work_J_per_kg, exact, 1e-2 * exact);
    // Duration: the Hertz contact time at 1 m/s, 4.06e-5 s for the elastic impact; damping at
    // e = 0.6 lengthens it by a few per cent. The last frame in contact is up to H before the end.
    const double tc = hertz_contact_time_s(mstar, 0.00025, 1e8 / (2 * (1 - 0.09)), v);
    EXPECT_GT(im.duration_s, tc - 2 * 1.5e-6);
    EXPECT_LT(im.duration_s, 1.1 * tc);
    // The restitution LIGGGHTS applied (0.5946/1.0 in the dump) sets what the damping dissipated:
    // 1/2 m* v^2 (1 - e^2) for the whole contact, less the tail after the last frame.
    EXPECT_NEAR(im.dissipated_J, 0.5 * mstar * (1 - 0.5946 * 0.5946), 0.02 * 0.5 * mstar);
  }
}

TEST(LiggghtsDump, OnsetBackIntegrationRecoversTheApproachSpeedOfTheExactLaw) {
  // Forward along the law from zero overlap with a fine RK4, then back from a state in between.
  const auto pc = make_pair_constants(1e8, 0.3, 1e8, 0.3, 0.6, 0.5, 0.01);
  const ContactReconstructor::NormalLaw law{pc.normal.youngs_star_Pa, pc.damping.damping_factor};
  const double mstar = 6.545e-7, rstar = 2.5e-4, u0 = 1.3;
  double d = 0.0, u = u0;
  const double h = 1e-9;
  auto acc = [&](double dd, double vv) {
    if (dd <= 0) return 0.0;
    const double a = std::sqrt(rstar * dd);
    return -(4.0 / 3.0 * law.youngs_star_Pa * a * dd + law.damping_factor * std::sqrt(2 * law.youngs_star_Pa * a * mstar) * vv) /
           mstar;
  };
  for (int k = 0; k < 2500; ++k) {  // 2.5 us, 1.7 steps of the lab mill
    const double k1d = u, k1v = acc(d, u);
    const double k2d = u + 0.5 * h * k1v, k2v = acc(d + 0.5 * h * k1d, u + 0.5 * h * k1v);
    const double k3d = u + 0.5 * h * k2v, k3v = acc(d + 0.5 * h * k2d, u + 0.5 * h * k2v);
    const double k4d = u + h * k3v, k4v = acc(d + h * k3d, u + h * k3v);
    d += h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
    u += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  ASSERT_LT(u, u0 - 1e-3);  // the law has acted
  const OnsetSpeed os = onset_speed(law, mstar, rstar, d, u, 3e-6, 0.25 * 1.5e-6);
  // RK4 at dt/4 on a force that grows as delta^1.5 from zero: the first substep sees a force that
  // is not smooth at delta = 0, an error of order F(h) h / m* ~ 1e-7 m/s.
  EXPECT_NEAR(os.u_onset_m_per_s, u0, 1e-6);
  EXPECT_NEAR(os.back_s, 2.5e-6, 1e-8);
}

}  // namespace
}  // namespace millpbm::dem
