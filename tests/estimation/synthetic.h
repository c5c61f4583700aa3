// Synthetic measured PSDs for the estimation tests: the forward PBM of src/ (the code `millpbm
// predict` runs) on a sieve grid at given times, optionally with seeded relative noise.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "estimation/parametrised_model.h"
#include "estimation/psd_data.h"
#include "src/solver.h"

namespace millpbm::estimation::testing {

inline MeasuredPsd synthetic_psd(const ParametrisedModel& model, const std::vector<double>& values,
                                 const std::vector<double>& feed, const std::vector<double>& times_min) {
  ModelInstance instance = model.instantiate(values);
  std::vector<double> times_s;
  for (double t : times_min) times_s.push_back(60.0 * t);
  SolverOptions so;
  // Far tighter than the fit's integration, so that the data's own error does not limit recovery.
  so.relative_tolerance = 1e-12;
  so.absolute_tolerance = 1e-16;
  Trajectory traj = make_cvode_solver()->solve(*instance.model, feed, times_s, so);
  MeasuredPsd psd;
  psd.source = "synthetic";
  psd.quantity = "retained_fraction";
  psd.upper_edges_m.assign(model.grid().upper_edges_m().begin(), model.grid().upper_edges_m().end());
  psd.times_s = times_s;
  psd.mass_fraction = traj.mass_fraction;
  return psd;
}

// Multiplies every measured value (not the feed) by 1 + relative·N(0, 1).
inline MeasuredPsd with_relative_noise(MeasuredPsd psd, double relative, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (std::size_t t = 1; t < psd.mass_fraction.size(); ++t)
    for (double& v : psd.mass_fraction[t]) v *= 1.0 + relative * normal(rng);
  return psd;
}

inline std::vector<double> geometric_edges(double top_m, double ratio, std::size_t classes) {
  std::vector<double> e;
  for (std::size_t i = 0; i < classes; ++i) e.push_back(top_m / std::pow(ratio, static_cast<double>(i)));
  return e;
}

}  // namespace millpbm::estimation::testing
