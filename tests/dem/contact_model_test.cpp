// Chung & Ooi (2011) benchmark tests 1–4 of the contact law, run through the full engine (neighbour
// list, wall contacts, impact records), against Hertz theory and rigid-body impact theory.
#include "dem/contact_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/simulation.h"
#include "dem/timestep.h"
#include "dem_test_util.h"

namespace millpbm::dem {
namespace {

using testing::feed_particle;
using testing::two_material_config;

constexpr double kPi = std::numbers::pi;
double sphere_mass(double rho, double r) { return rho * 4.0 / 3.0 * kPi * r * r * r; }

// Runs until the single impact record is complete; returns it.
Impact run_single_impact(Simulation& sim, std::uint64_t max_steps) {
  sim.start_recording();
  for (std::uint64_t s = 0; s < max_steps; s += 100) {
    sim.run(100);
    const auto& im = sim.impacts();
    if (!im.empty() && im[0].complete && sim.active_contacts() == 0) break;
  }
  EXPECT_GE(sim.impacts().size(), 1u);
  return sim.impacts().empty() ? Impact{} : sim.impacts()[0];
}

// Test 1: elastic head-on impact of two identical spheres, C&O's two materials (alumina: E 380 GPa,
// nu 0.23, rho 4000 kg/m3; cast iron: E 100 GPa, nu 0.25, rho 7000 kg/m3), R 0.1 m, 0.2 m/s each.
// dt = t_c / 2000 makes the step error on t_c 0.05 %; the 1 % tolerance is the issue's.
TEST(ChungOoi, Test1SphereSphereElasticPeakForceAndContactTimeMatchHertz) {
  for (const auto& [youngs, poisson, rho] : {std::tuple{3.8e11, 0.23, 4000.0}, std::tuple{1.0e11, 0.25, 7000.0}}) {
    const double r = 0.1, v = 0.2;
    MillConfig cfg = two_material_config(youngs, poisson, rho, 1.0, 0.0);
    const double m = sphere_mass(rho, r), mstar = 0.5 * m, rstar = 0.5 * r;
    const double ystar = 1.0 / (2.0 * (1.0 - poisson * poisson) / youngs);
    const double tc = hertz_contact_time_s(mstar, rstar, ystar, 2.0 * v);
    const double fmax = hertz_peak_force_N(mstar, rstar, ystar, 2.0 * v);
    const double dt = tc / 2000.0;
    Simulation sim(
        cfg, dt,
        {feed_particle(0.0, 0.0, -r - 1e-5, 0, 0, v, 2 * r), feed_particle(0.0, 0.0, r + 1e-5, 0, 0, -v, 2 * r)},
        false);
    const Impact im = run_single_impact(sim, 20000);
    EXPECT_NEAR(im.duration_s / tc, 1.0, 0.01) << "E " << youngs;
    EXPECT_NEAR(im.peak_normal_force_N / fmax, 1.0, 0.01) << "E " << youngs;
    EXPECT_EQ(sim.impacts().size(), 2u);  // one record per feed particle
  }
}

// Test 2: elastic normal impact of a sphere on a rigid plane (the drum's end wall), 0.2 m/s.
TEST(ChungOoi, Test2SphereWallElasticPeakForceAndContactTimeMatchHertz) {
  for (const auto& [youngs, poisson, rho] : {std::tuple{3.8e11, 0.23, 4000.0}, std::tuple{1.0e11, 0.25, 7000.0}}) {
    const double r = 0.1, v = 0.2;
    MillConfig cfg = two_material_config(youngs, poisson, rho, 1.0, 0.0);
    const double m = sphere_mass(rho, r);
    const double ystar = youngs / (1.0 - poisson * poisson);  // rigid wall
    const double tc = hertz_contact_time_s(m, r, ystar, v);
    const double fmax = hertz_peak_force_N(m, r, ystar, v);
    Simulation sim(cfg, tc / 2000.0, {feed_particle(0.0, 0.0, r + 1e-5, 0, 0, -v, 2 * r)});
    const Impact im = run_single_impact(sim, 20000);
    EXPECT_EQ(im.partner, kWallCapLow);
    EXPECT_NEAR(im.duration_s / tc, 1.0, 0.01);
    EXPECT_NEAR(im.peak_normal_force_N / fmax, 1.0, 0.01);
    EXPECT_NEAR(sim.vz(0) / v, 1.0, 1e-3);  // elastic: the speed comes back
  }
}

// Test 3: restitution. The contact ends when the overlap returns to zero and the normal force is
// not clamped (dem/contact_model.h), so the achieved e equals the target at every speed; the
// 0.5 % tolerance covers the O(dt) error of velocity Verlet with velocity-dependent damping (the
// damping sees the half-step velocity, as in LIGGGHTS): at t_c / 200 it is 1.2 % for e = 0.1 and
// shrinks in proportion to dt, so the test runs at t_c / 1000.
TEST(ChungOoi, Test3RestitutionEqualsTargetWithUnclampedContactEnd) {
  const double r = 0.005, rho = 2500.0, youngs = 1e8, poisson = 0.3;
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    for (double v : {0.05, 1.0}) {
      MillConfig cfg = two_material_config(youngs, poisson, rho, e, 0.0);
      const double tc = hertz_contact_time_s(sphere_mass(rho, r), r, youngs / (1 - poisson * poisson), v);
      Simulation sim(cfg, tc / 1000.0, {feed_particle(0.0, 0.0, r + 1e-7, 0, 0, -v, 2 * r)});
      run_single_impact(sim, 200000);
      EXPECT_NEAR(sim.vz(0) / v, e, 0.005 * e) << "e " << e << " v " << v;
    }
  }
}

// Test 4: oblique impact on a plane with friction, elastic in the normal direction as in C&O
// (aluminium alloy sphere, R 2.5 mm, E 70 GPa, nu 0.33, mu 0.092, 3.9 m/s). Above the gross-sliding
// angle (tan theta > 7/2 mu (1 + e)) the sphere slides throughout, and rigid-body theory gives
// v_t' = v_t - mu (1 + e) v_n and omega' = 5/2 mu (1 + e) v_n / R.
// (With damping, e < 1, the unclamped normal force turns attractive near contact end; friction
// is capped by the compressive force only, so the friction impulse exceeds mu times the net
// normal impulse by the attractive tail: +11 % at e = 0.5. See dem/README.md.)
TEST(ChungOoi, Test4ObliqueImpactTangentialReboundAndSpinMatchRigidBodyTheory) {
  const double r = 0.0025, rho = 2700.0, youngs = 7.0e10, poisson = 0.33, mu = 0.092, e = 1.0, speed = 3.9;
  for (double angle_deg : {40.0, 50.0, 60.0, 70.0, 80.0}) {
    const double th = angle_deg * kPi / 180.0;
    const double vn = speed * std::cos(th), vt = speed * std::sin(th);
    ASSERT_GT(vt / vn, 3.5 * mu * (1 + e));
    MillConfig cfg = two_material_config(youngs, poisson, rho, e, mu);
    const double tc = hertz_contact_time_s(sphere_mass(rho, r), r, youngs / (1 - poisson * poisson), vn);
    Simulation sim(cfg, tc / 500.0, {feed_particle(0.0, 0.0, r + 1e-7, vt, 0, -vn, 2 * r)});
    run_single_impact(sim, 200000);
    const double vt_theory = vt - mu * (1 + e) * vn;
    const double spin_theory = 2.5 * mu * (1 + e) * vn / r;
    EXPECT_NEAR(sim.vx(0) / vt_theory, 1.0, 0.02) << angle_deg;
    // The wall at z = 0 with normal +z: sliding in +x spins the sphere about -y... sign by the
    // right-hand rule: friction -x at the contact point -r z gives torque (-r z) x (-F x) = +r F y.
    EXPECT_NEAR(sim.wy(0) / spin_theory, 1.0, 0.02) << angle_deg;
    EXPECT_NEAR(sim.vz(0) / (e * vn), 1.0, 0.01) << angle_deg;
  }
}

// Constant-torque rolling resistance: a sphere rolling on a plane decelerates uniformly at
// a = 5/7 mu_r g (torque mu_r R m g on I_contact = 7/5 m R^2 when rolling without slip).
TEST(RollingResistance, RollingSphereDeceleratesAtConstantRate) {
  const double r = 0.003, rho = 7800.0, mur = 0.01, g = 9.81;
  MillConfig cfg = two_material_config(1e8, 0.3, rho, 0.5, 0.5, mur, 1e8, 0.3);
  cfg.gravity_m_s2 = 0.0;
  // Gravity along -y in the engine; put the sphere on the shell bottom of a huge drum instead: use
  // the low end wall with a "gravity" push along -z is not available, so load it with the drum:
  // the sphere rests on the shell at y = -R + r under gravity.
  cfg.gravity_m_s2 = g;
  cfg.drum.diameter_m = 200.0;  // locally flat shell
  cfg.drum.length_m = 0.1;
  const double y0 = -100.0 + r * (1.0 - 1e-4);
  const double v0 = 0.05;
  ParticleInit p = feed_particle(0.0, y0, 0.05, v0, 0.0, 0.0, 2 * r);
  p.wz = -v0 / r;  // rolling without slip in +x on a floor below
  const double tc = hertz_contact_time_s(sphere_mass(rho, r), r, 1e8 / (2 * (1 - 0.09)), 0.1);
  Simulation sim(cfg, tc / 50.0, {p});
  sim.run(static_cast<std::uint64_t>(0.05 / sim.dt_s()));  // let the contact settle
  const double va = sim.vx(0), ta = sim.time_s();
  sim.run(static_cast<std::uint64_t>(0.2 / sim.dt_s()));
  const double decel = (va - sim.vx(0)) / (sim.time_s() - ta);
  EXPECT_NEAR(decel / (5.0 / 7.0 * mur * g), 1.0, 0.05);
}

}  // namespace
}  // namespace millpbm::dem

namespace millpbm::dem {
namespace {

using testing::feed_particle;

// A feed particle at rest, nipped between two balls closing at 0.5 m/s each: its onset energy
// (approach speed of each ball, ½ v² = 0.125 J/kg) misses the balls' kinetic energy that the
// particle absorbs while squeezed; the loading work carries it (docs/science.md §5). By symmetry the
// grain stays at rest and both balls stop at the common maximum overlap, so the two loading works
// add up to the balls' whole kinetic energy 2 x ½ m_b v² = 2.2e-4 J (1 % for the trapezoid rule).
TEST(Impacts, NippedParticleContactWorkCarriesTheBallsEnergy) {
  MillConfig cfg = testing::two_material_config(1e8, 0.3, 7800, 0.8, 0.4, 0.0, 1e8, 0.3);
  cfg.materials.push_back({"glass", 2500, 1e8, 0.3});
  cfg.pair_table.assign(3, std::vector<Interaction>(3, Interaction{0.6, 0.5, 0.0}));
  cfg.pair_defined.assign(3, std::vector<bool>(3, true));
  const double rb = 0.003, rf = 0.0005, v = 0.5;
  ParticleInit left = feed_particle(-(rb + rf + 1e-6), 0, 0, v, 0, 0, 2 * rb);
  ParticleInit right = feed_particle(rb + rf + 1e-6, 0, 0, -v, 0, 0, 2 * rb);
  left.feed = right.feed = false;
  ParticleInit grain = feed_particle(0, 0, 0, 0, 0, 0, 2 * rf);
  grain.material = 2;
  Simulation sim(cfg, 2e-7, {left, right, grain}, false);
  sim.start_recording();
  sim.run(20000);
  sim.stop_recording();
  ASSERT_EQ(sim.impacts().size(), 2u);
  double work = 0.0;
  for (const Impact& im : sim.impacts()) {
    EXPECT_EQ(im.partner_type, static_cast<std::int8_t>(PartnerType::kBall));
    EXPECT_NEAR(im.onset_J_per_kg / (0.5 * v * v), 1.0, 0.02);
    EXPECT_GT(im.contact_work_J_per_kg, 10.0 * im.onset_J_per_kg);
    work += im.contact_work_J_per_kg * sim.mass_kg(2);
  }
  const double ball_energy = 2.0 * 0.5 * sim.mass_kg(0) * v * v;
  EXPECT_NEAR(work / ball_energy, 1.0, 0.01);
}

// The shipped mill files load, and their time steps are within the stable limit.
TEST(Datasets, ShippedMillFilesLoadWithStableTimeSteps) {
  for (const char* name : {"lab_mill.toml", "lab_mill_liggghts_regions.toml", "lifter_mill_polydisperse.toml"}) {
    const MillConfig cfg = load_mill_config(std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/" + name);
    const TimeStepLimit lim = time_step_limit(cfg);
    EXPECT_LE(choose_time_step_s(cfg, lim), lim.stable_dt_s) << name;
    EXPECT_GT(cfg.balls.count, 0u) << name;
    EXPECT_FALSE(cfg.feed.empty()) << name;
  }
}

}  // namespace
}  // namespace millpbm::dem
