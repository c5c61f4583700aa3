// Whole-engine properties: energy conservation without dissipation, the flow regime on either
// side of the critical speed, containment, the drum power / dissipation balance, determinism and
// bit-identical restart.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "dem/simulation.h"
#include "dem/timestep.h"
#include "dem_test_util.h"

namespace millpbm::dem {
namespace {

// Lab drum (0.10 m x 0.05 m, 64 facets) with `balls` steel balls of 6 mm and `feed` glass
// particles of 1 mm, reduced modulus 1e8 Pa (docs/lab_mill_reference.md).
MillConfig lab_drum(std::size_t balls, std::size_t feed, double speed_fraction, int facets = 64) {
  MillConfig c;
  c.source_path = "lab_drum";
  c.drum.diameter_m = 0.10;
  c.drum.length_m = 0.05;
  c.drum.facets = facets;
  c.drum.material = 0;
  c.materials = {{"steel", 7800, 1e8, 0.3}, {"glass", 2500, 1e8, 0.3}};
  c.pair_table = {{{0.8, 0.4, 0.01}, {0.6, 0.5, 0.01}}, {{0.6, 0.5, 0.01}, {0.6, 0.5, 0.01}}};
  c.pair_defined.assign(2, std::vector<bool>(2, true));
  c.ball_material = 0;
  c.balls = testing::size_class(0.006, balls, 1.0);
  c.feed_material = 1;
  if (feed > 0) c.feed = {testing::size_class(0.001, feed, 1.0)};
  c.drum.speed_fraction_critical = speed_fraction;
  c.drum.speed_rev_per_s = speed_fraction * critical_speed_rev_per_s(0.10, 0.006, 9.81);
  return c;
}

double total_energy(const Simulation& s) {
  const EnergyState e = s.energy();
  return e.kinetic_J + e.potential_J + e.elastic_J;
}

// Without damping, friction and rolling resistance, and with a resting exact-cylinder drum, the
// mechanical energy is conserved up to the O(dt^2) error of velocity Verlet: 0.1 % of the energy
// released by the fall (m g D) is two orders above what dt = t_c/20 gives.
TEST(Engine, EnergyIsConservedWithoutDampingAndFriction) {
  MillConfig cfg = lab_drum(40, 0, 0.0, 0);
  for (auto& row : cfg.pair_table)
    for (auto& in : row) in = {1.0, 0.0, 0.0};
  cfg.run.seed = 3;
  const double dt = time_step_limit(cfg).stable_dt_s;
  Simulation sim(cfg, dt, insert_charge(cfg));
  double mass = 0.0;
  for (std::size_t i = 0; i < sim.size(); ++i) mass += sim.mass_kg(i);
  const double scale = mass * 9.81 * cfg.drum.diameter_m;
  const double e0 = total_energy(sim);
  double worst = 0.0;
  for (int k = 0; k < 30; ++k) {
    sim.run(static_cast<std::uint64_t>(0.01 / dt));
    worst = std::max(worst, std::abs(total_energy(sim) - e0));
  }
  EXPECT_LT(worst / scale, 1e-3);
  EXPECT_GT(sim.energy().kinetic_J, 0.05 * scale);  // the balls really fell and bounced
}

// Above the critical speed the charge rides with the shell; below it the charge cascades
// around the bottom. Measured on the lab charge of 625 balls after 1.5 s: the mean angular speed
// of the balls about the axis relative to the drum's, and the charge's centre of mass (a ring on
// the shell has it on the axis; a cascading bed low and towards the rising side).
struct FlowState {
  double angular_ratio = 0.0;  // mean (x vy - y vx) / rho^2 over balls, divided by omega
  double cm_x_m = 0.0, cm_y_m = 0.0;
};
FlowState flow_state(double speed_fraction) {
  MillConfig cfg = lab_drum(625, 0, speed_fraction);
  const double dt = time_step_limit(cfg).stable_dt_s;
  Simulation sim(cfg, dt, insert_charge(cfg));
  sim.run(static_cast<std::uint64_t>(1.5 / dt));
  FlowState f;
  const double omega = sim.drum_omega_rad_per_s();
  for (std::size_t i = 0; i < sim.size(); ++i) {
    const double rho2 = sim.x(i) * sim.x(i) + sim.y(i) * sim.y(i);
    f.angular_ratio += (sim.x(i) * sim.vy(i) - sim.y(i) * sim.vx(i)) / rho2 / omega;
    f.cm_x_m += sim.x(i);
    f.cm_y_m += sim.y(i);
  }
  const double n = static_cast<double>(sim.size());
  f.angular_ratio /= n;
  f.cm_x_m /= n;
  f.cm_y_m /= n;
  return f;
}

TEST(Engine, DrumAboveCriticalSpeedCentrifuges) {
  // At 2 n_c (n_c assumes no slip; a real charge needs somewhat more) the whole charge co-rotates.
  const FlowState f = flow_state(2.0);
  EXPECT_GT(f.angular_ratio, 0.97);
  EXPECT_LT(std::hypot(f.cm_x_m, f.cm_y_m), 0.005);  // within R/10 of the axis: a ring
}

TEST(Engine, DrumBelowCriticalSpeedCascades) {
  const FlowState f = flow_state(0.5);
  EXPECT_LT(f.angular_ratio, 0.5);
  EXPECT_LT(f.cm_y_m, -0.015);  // the bed stays in the lower part
  EXPECT_GT(f.cm_x_m, 0.005);   // lifted towards the rising side (+x for counter-clockwise)
}

// No particle leaves the drum, on the lab charge with feed (the strongest test: 1 mm particles
// between 6 mm balls and the facets) and in a drum with lifters.
TEST(Engine, NoParticleEverLeavesTheDrum) {
  for (int lifters : {0, 4}) {
    MillConfig cfg = lab_drum(300, 200, 0.75);
    if (lifters) cfg.drum.lifters = {lifters, 0.008, 0.006};
    Simulation sim(cfg, 1.5e-6, insert_charge(cfg));
    for (int k = 0; k < 60; ++k) {
      sim.run(2000);
      ASSERT_LE(sim.max_escape_m(), 0.0) << "lifters " << lifters << " t " << sim.time_s();
    }
  }
}

// At steady state the drum's power equals the dissipation. Balls only (dt = 1.2e-5 s), 1 s of
// settling, a 3 s window: the change of mechanical energy over the window is a few per mille
// of the work, so 5 % is the tolerance, not a numerical one. The bookkeeping identity
// W = D + d(kinetic + potential), exact for velocity Verlet with the trapezoid rule of the
// contact work, is checked to 1e-3 (round-off and the wall-contact closing terms).
TEST(Engine, DrumPowerEqualsDissipationAtSteadyState) {
  MillConfig cfg = lab_drum(200, 0, 0.7);
  const double dt = time_step_limit(cfg).stable_dt_s;
  Simulation sim(cfg, dt, insert_charge(cfg));
  sim.run(static_cast<std::uint64_t>(1.0 / dt));
  sim.start_recording();
  const EnergyState s0 = sim.energy();
  sim.run(static_cast<std::uint64_t>(3.0 / dt));
  sim.stop_recording();
  const EnergyState s1 = sim.energy();
  const double de = s1.kinetic_J + s1.potential_J - s0.kinetic_J - s0.potential_J;
  ASSERT_GT(sim.drum_work_J(), 0.0);
  EXPECT_NEAR(sim.dissipated_J() / sim.drum_work_J(), 1.0, 0.05);
  EXPECT_NEAR((sim.dissipated_J() + de) / sim.drum_work_J(), 1.0, 1e-3);
}

// Same seed and thread count: identical trajectories (also with 2 threads, whose per-thread force
// buffers are reduced in a fixed order).
TEST(Engine, RunsAreDeterministicForSeedAndThreadCount) {
  for (int threads : {1, 2}) {
    MillConfig cfg = lab_drum(100, 100, 0.7);
    cfg.run.threads = threads;
    Simulation a(cfg, 1.5e-6, insert_charge(cfg));
    Simulation b(cfg, 1.5e-6, insert_charge(cfg));
    a.start_recording();
    b.start_recording();
    // Short for 2 threads: the test machine may be oversubscribed, and OpenMP barriers then crawl.
    a.run(threads == 1 ? 30000 : 4000);
    b.run(threads == 1 ? 30000 : 4000);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a.x(i), b.x(i)) << threads;
      ASSERT_EQ(a.vy(i), b.vy(i)) << threads;
      ASSERT_EQ(a.wz(i), b.wz(i)) << threads;
    }
    ASSERT_EQ(a.impacts().size(), b.impacts().size());
  }
}

// A run that checkpoints halfway and restarts in a fresh engine ends bit-identical to one that
// ran straight through (positions, spins, impact records, energy accumulators).
TEST(Engine, RestartFromCheckpointContinuesBitIdentically) {
  MillConfig cfg = lab_drum(100, 100, 0.7);
  const auto path = (std::filesystem::temp_directory_path() / "millpbm_dem_restart_test.bin").string();
  Simulation straight(cfg, 1.5e-6, insert_charge(cfg));
  straight.run(5000);
  straight.start_recording();
  straight.run(10000);
  straight.save_checkpoint(path);
  straight.run(15000);
  Simulation restarted(cfg, 1.5e-6, insert_charge(cfg));
  restarted.load_checkpoint(path);
  restarted.run(15000);
  std::remove(path.c_str());
  ASSERT_EQ(restarted.step_count(), straight.step_count());
  for (std::size_t i = 0; i < straight.size(); ++i) {
    ASSERT_EQ(restarted.x(i), straight.x(i));
    ASSERT_EQ(restarted.z(i), straight.z(i));
    ASSERT_EQ(restarted.vx(i), straight.vx(i));
    ASSERT_EQ(restarted.wy(i), straight.wy(i));
  }
  ASSERT_EQ(restarted.impacts().size(), straight.impacts().size());
  for (std::size_t k = 0; k < straight.impacts().size(); ++k)
    ASSERT_EQ(restarted.impacts()[k].contact_work_J_per_kg, straight.impacts()[k].contact_work_J_per_kg);
  EXPECT_EQ(restarted.dissipated_J(), straight.dissipated_J());
  EXPECT_EQ(restarted.drum_work_J(), straight.drum_work_J());
}

// An isolated binary impact turns all of 1/2 m* v^2 into loading work: the viscous term removes
// what the spring does not store by the maximum overlap, so contact work = onset energy.
TEST(Impacts, ContactWorkOfAnIsolatedImpactEqualsOnsetEnergy) {
  const double r = 0.0005, v = 0.8;
  MillConfig cfg = testing::two_material_config(1e8, 0.3, 2500, 0.6, 0.5, 0.01, 1e8, 0.3);
  Simulation sim(cfg, 1.5e-7, {testing::feed_particle(0, 0, r + 1e-7, 0.1, 0, -v, 2 * r)});
  sim.start_recording();
  sim.run(3000);
  sim.stop_recording();
  ASSERT_EQ(sim.impacts().size(), 1u);
  const Impact& im = sim.impacts()[0];
  EXPECT_EQ(im.partner_type, static_cast<std::int8_t>(PartnerType::kWall));
  EXPECT_NEAR(im.onset_J_per_kg / (0.5 * v * v), 1.0, 0.01);  // first-step speed within 1 %
  EXPECT_NEAR(im.contact_work_J_per_kg / im.onset_J_per_kg, 1.0, 0.02);
  EXPECT_EQ(im.complete, 1);
  // Dissipated: 1 - e^2 of the normal energy plus the friction loss, less than the total.
  EXPECT_GT(im.dissipated_J, (1 - 0.6 * 0.6) * 0.5 * sim.mass_kg(0) * v * v * 0.99);
}

}  // namespace
}  // namespace millpbm::dem
