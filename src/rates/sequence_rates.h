// DEM-predicted breakage from each particle's own recorded impact sequence, without a Poisson
// assumption (issue 22; `millpbm rates SPECTRA MATERIAL --form sequence`): the unbroken share of
// every feed class,
//
//   S_seq(t) = (1/N) Σ_p P(particle p survives its recorded impacts up to t),
//
// over every feed particle of the class (those never hit too). The reference definition for
// Vogel–Peukert is datasets/experiments/exposure.py: per-impact sampling, so P = exp(−A_p(t)),
// A_p(t) = Σ_{t_i ≤ t} f_Mat (x_i E_i − x·W_min)⁺. For a UFRJ material (src/particle/ufrj_strength.h) a
// particle of initial strength E0 survives its impacts if each finds it stronger than itself, each
// weaker one weakening it; P = Pr over E0 ~ F, evaluated by quadrature on `strength_nodes` equal-
// probability nodes of F (midpoints u_j = (j + ½)/K, the node's E0 = F⁻¹(u_j)): the survivors are the
// nodes above a threshold, so the error of P is at most 1/(2K) per particle (docs/science.md §6c).
//
// The impacts are streamed from the /impacts table of a spectra.h5 recorded with
// `[spectra] raw_impacts = true` (dem::ImpactStream), in the order they began; the state is one
// number (Vogel–Peukert: A_p) or K (UFRJ: the nodes' strengths) per feed particle: memory
// O(particles), not O(impacts).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "src/particle/ufrj_strength.h"
#include "src/rates/vogel_peukert_rates.h"

namespace millpbm {

struct SequenceMaterial {
  bool ufrj = false;  // false: Vogel–Peukert
  VogelPeukertMaterial vogel_peukert;
  dem::UfrjMaterial ufrj_material;
};

// Reads MATERIAL.toml: `model = "vogel_peukert"` (default; f_mat_kg_per_J_m, x_w_min_J_m_per_kg)
// or `model = "ufrj"` (e_inf_J_per_kg, d0_m, phi_size, sigma_ln, e_max_ratio, gamma_damage, with the
// ranges of the mill file's [breakage]). InputError naming the file and key otherwise.
SequenceMaterial load_sequence_material(const std::string& path);

struct SequenceOptions {
  ImpactEnergy energy = ImpactEnergy::kWork;
  // The times t >= 0 [s from the window's start] at which S_seq is evaluated, increasing; empty:
  // `points` + 1 equally spaced times over the recording window, 0 included.
  std::vector<double> times_s;
  int points = 20;
  // The simulated time at which the window began (the /impacts time_s count from the run's start);
  // NaN: the file's window_start_s attribute.
  double window_start_s = NAN;
  int strength_nodes = 64;     // K of the UFRJ quadrature (1 when σ = 0)
  std::size_t chunk = 65536;   // impacts read at a time
};

struct SequenceClass {
  double upper_m = 0.0, lower_m = 0.0, representative_m = 0.0;
  std::int64_t particles = 0;      // N of the class (feed particles, hit or not)
  std::int64_t particles_hit = 0;  // particles with at least one impact in [0, last time]
  std::int64_t impacts = 0;        // impacts in [0, last time]
  std::vector<double> survival;    // S_seq at each time
  // The effective first-order rate of the curve [1/s]: −ln S(T)/T at the last time T; the
  // least-squares slope of −ln S through the origin over the times t > 0; and k of exp(−k t)
  // fitted to S by least squares at the times t > 0 (as exposure.py's fit_first_order and
  // `millpbm fit` see the top class). Infinite where S reaches 0.
  double k_window_per_s = 0.0, k_slope_per_s = 0.0, k_fit_per_s = 0.0;
};

struct SequenceResult {
  std::vector<double> times_s;
  std::vector<SequenceClass> classes;  // coarsest first
  double window_s = 0.0, window_start_s = 0.0;
  std::uint64_t impacts_read = 0;
  std::size_t state_bytes = 0;  // the per-particle state held during the pass
  int strength_nodes = 0;       // K used (0 for Vogel–Peukert)
};

// The pass over the impacts. InputError (naming the file) for a file without /impacts, impacts out of
// time order, particle ids outside the run's, times outside the window.
SequenceResult sequence_survival(const std::string& spectra_path, const SequenceMaterial& material,
                                 const SequenceOptions& options);

// k of exp(−k t) fitted by least squares to s(t) at the times t > 0 (Brent's minimisation on
// [0, 50 / max t], to 1e-12 relative): the same estimator as exposure.py's fit_first_order.
double fit_first_order_per_s(const std::vector<double>& times_s, const std::vector<double>& survival);

// DIR/sequence.csv (time_s, then survival_class_K_fraction per class) and DIR/sequence_rates.csv
// (per class: edges, particles, impacts, the three k), and DIR/sequence.h5 (the same), atomically.
void write_sequence_csv(const SequenceResult& r, const std::string& curve_path, const std::string& rates_path,
                        const std::string& header_comment);
void write_sequence_h5(const SequenceResult& r, const std::string& path, const std::string& header_comment);

}  // namespace millpbm
