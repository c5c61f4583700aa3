// Breakage inside the DEM (issue 9): the per-impact breakage decision, the state of a run with
// breakage (random stream, events, pan mass, PSD rows) and the placement of the fragments. The
// engine (dem/simulation_breakage.cpp) calls these when the contact ledger knows an impact's
// energy (the end of the loading phase for the contact work, the onset for the onset energy);
// the fragments themselves are drawn in dem/fragment_sampling.h. See dem/README.md, "Breakage".
#pragma once

#include <cstdint>
#include <vector>

#include "dem/breakage_rng.h"
#include "dem/fragment_sampling.h"
#include "dem/mill_config.h"

namespace millpbm::dem {

// Vogel–Peukert probability that one impact of mass-specific energy E [J/kg] breaks a particle of
// diameter x (docs/science.md §6, k = 1): 1 − exp(−f_Mat x (E − W_min(x))⁺), W_min(x) =
// (x·W_min) / x with the particle's own diameter.
double breakage_probability(double f_mat_kg_per_J_m, double x_w_min_J_m_per_kg, double diameter_m,
                            double energy_J_per_kg);

// One breakage. Stored raw in checkpoints: keep the layout.
struct BreakageEvent {
  double time_s = 0.0;            // simulated time since the start of the recording window
  std::int32_t particle = 0;      // engine index of the parent at that time (the largest fragment takes it)
  std::int32_t fragments = 0;     // fragments that stay in the simulation
  double diameter_m = 0.0;        // parent diameter
  double energy_J_per_kg = 0.0;   // the impact energy that broke it (work or onset)
  double mass_kg = 0.0;           // parent mass
  double pan_kg = 0.0;            // mass finer than min_diameter_m, gone to the pan
  // Mass of the fragments that stay in the parent's sieve class (psd_upper_um), and that class
  // (0 = coarsest): a PBM counts only the mass that leaves a class as broken (b_ii = 0).
  double same_class_kg = 0.0;
  std::int32_t parent_class = 0;
};

// How far one overlap relaxation step may move a fragment pair apart, as a speed [m/s]: the
// fragments start inside their parent's volume, overlapping one another; their mutual contact
// force is switched off until they no longer overlap, and meanwhile every step pushes each
// overlapping sibling pair apart by at most this speed × dt (positions only, velocities kept),
// so the separation injects no kinetic energy (a Hertz spring compressed by the full overlap
// would shoot them apart at several m/s). 0.05 m/s is a tenth of the shell speed of the lab mill.
inline constexpr double kFragmentRelaxSpeed_m_per_s = 0.05;
// Placement sweeps inside the parent's sphere before the run continues (bounded work per break).
inline constexpr int kFragmentPlacementSweeps = 20;

// Centres (relative to the parent's centre) for fragments of radii `radius_m` inside a parent of
// radius `parent_radius_m`: random points with |c_k| <= R − r_k, then kFragmentPlacementSweeps
// sweeps that push overlapping pairs apart and back inside that bound. Returns 3 n values.
std::vector<double> place_fragments(const std::vector<double>& radius_m, double parent_radius_m, BreakageRng& rng);

// The breakage state of a run: configuration, random stream, events, pan, PSD rows.
class BreakageState {
 public:
  BreakageState(const BreakageConfig& config, std::uint64_t seed, double feed_mass_kg);

  const BreakageConfig& config() const { return config_; }
  const AustinFragments& fragments() const { return austin_; }

  // Vogel–Peukert: draws whether an impact of energy E on a particle of diameter x breaks it.
  // Draws nothing when the probability is 0 (below the threshold), so sub-threshold impacts never
  // break.
  bool decide(double diameter_m, double energy_J_per_kg);
  // UFRJ (config().is_ufrj()): draws the initial strength of a new particle (a feed particle at
  // insertion or a fragment at its birth) of diameter x from F of src/particle/ufrj_strength.h, one
  // uniform of the breakage stream. Draws nothing (returns +inf) for the Vogel–Peukert model.
  double draw_strength(double diameter_m);

  // Appends a PSD row at window time t from the simulated feed particles' diameters and masses.
  void record_psd(double time_s, std::uint64_t window_steps, const std::vector<double>& diameters_m,
                  const std::vector<double>& masses_kg);

  // Number of sieve classes (the pan included) = psd_upper_um.size().
  std::size_t classes() const { return config_.psd_upper_um.size(); }
  // Class of a diameter: 0 = coarsest, classes() − 1 = pan.
  std::size_t class_of(double diameter_m) const;
  // Per sieve class: the share of the mass broken out of parents in that class that stayed in it
  // (NaN for a class without events).
  std::vector<double> same_class_shares() const;

  // The raw state (checkpoints, outputs).
  BreakageRng rng;
  std::vector<BreakageEvent> events;
  double pan_kg = 0.0;
  double feed_kg = 0.0;
  double broken_feed_kg = 0.0;                  // mass of the original feed particles that broke
  std::vector<double> psd_times_s;              // one per row
  std::vector<std::uint64_t> psd_window_steps;  // the window step of each row
  std::vector<double> psd_mass_kg;              // rows × classes(): mass per class (pan included)
  std::vector<double> psd_simulated_kg;         // mass still simulated, per row
  std::vector<double> psd_pan_kg;               // pan mass (fragments below min_diameter_m), per row

 private:
  BreakageConfig config_;
  AustinFragments austin_;
};

}  // namespace millpbm::dem
