// The pseudo-coupled PSD evolution of a study (issue 10, item 3; the study file's [evolution]):
// the DEM at the feed PSD gives k_i, the PBM forecasts the PSD at the next time with those k_i and
// the study's Austin B, the DEM runs again with that PSD as its feed, and so on. Whether k_i stays
// the same from step to step is the question (the seed paper: k is time-invariant at low powder
// filling U).
//
//   [evolution]
//   times_min = [0, 2, 5, 10]                          # DEM runs at these grinding times; first 0
//   breakage = { phi = 0.5, gamma = 1.0, beta = 4.0 }  # Austin B_ij (docs/science.md §4); delta optional
//
// The PBM grid is the DEM's feed classes (their edges, coarsest first) plus a pan below the finest
// class. The mill's feed must be monosized classes (`feed.diameter_m`, `feed.mass_fraction` all > 0)
// of a fixed mass (`feed.mass_kg` or `feed.powder_filling_U`, not `feed.count`), so that every step
// has the same powder filling. The pan cannot be a DEM class (it has no size), so a step's DEM feed
// carries the pan's mass in the finest class: the charge keeps its mass and U, and the finest
// class stands for all fines. Step s runs in DIR/variant_1/step_<s>/ (step 0 is DIR/variant_1/
// itself) under the same resume rule as the variants.
#pragma once

#include <string>
#include <vector>

#include "src/spectra/spectra.h"
#include "src/common/size_grid.h"
#include "src/pbm/breakage_function.h"
#include "app/study/study_file.h"

namespace millpbm::study {

struct EvolutionPlan {
  std::vector<double> times_min;     // strictly increasing, the first 0
  AustinBreakageParams breakage;     // phi, gamma, beta, delta
  std::vector<double> feed_fraction; // the variant's feed mass fractions, coarsest first
};

// Reads and checks [evolution] and the variant's feed (a study with [evolution] has one variant).
// Throws InputError naming the study file, the line and the key.
EvolutionPlan read_evolution(const StudyDefinition& study);

// The PBM grid of the evolution: the DEM classes' upper edges and a pan below the finest class.
SizeGrid evolution_grid(const dem::Spectra& spectra);

// The PSD after `dt_s` of grinding from `mass_fraction` (one per grid class, the pan last) with
// k_i = rate_per_s (one per DEM class, the pan excluded) and the plan's Austin B, first-order
// kinetics, by the exact (Reid) solution.
std::vector<double> forecast_psd(const SizeGrid& grid, const AustinBreakageParams& breakage,
                                 const std::vector<double>& mass_fraction, const std::vector<double>& rate_per_s,
                                 double dt_s);

// The mill file of step `step`: the variant's mill with `feed.mass_fraction` set to the DEM classes'
// fractions of `mass_fraction`, the pan's added to the finest class (header), under a comment
// naming the step.
std::string step_mill_toml(const StudyVariant& variant, int step, double time_min,
                           const std::vector<double>& mass_fraction);

// DIR/variant_1/step_<s>/ (step 0: the variant's own folder).
std::filesystem::path step_folder(const std::filesystem::path& out_dir, int step);

// One row set of evolution.csv.
struct EvolutionStep {
  int step = 0;
  double time_min = 0.0;
  std::vector<double> mass_fraction;  // per grid class, the pan last
  std::vector<double> rate_A_per_s;   // per grid class; the pan's is 0 (it never breaks)
};

// The text of evolution.csv: exactly step,time_min,class,mass_fraction,rate_A_per_s, a row per step
// and class (classes from 1 at the coarsest, the pan last).
std::string evolution_csv(const std::vector<EvolutionStep>& steps);

}  // namespace millpbm::study
