// Synthetic measured PSDs for the estimation tests: the forward PBM of src/ (the code `millpbm
// predict` runs) on a sieve grid at given times, optionally with seeded relative noise.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <random>
#include <vector>

#include "src/spectra/spectra.h"
#include "estimation/fit.h"
#include "estimation/parametrised_model.h"
#include "estimation/psd_data.h"
#include "src/pbm/solver.h"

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

// A synthetic DEM side for vogel-peukert: exponential energies (mean 30 J/kg, as quantiles) and,
// from class 3 on, each impact's own diameter spread ±10 % about x̄_i.
inline ImpactSpectrum synthetic_spectrum(const std::vector<double>& edges_m) {
  const SizeGrid grid = SizeGrid::from_upper_edges(edges_m);
  ImpactSpectrum s;
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    s.frequency_per_s.push_back(40.0 + static_cast<double>(i));
    std::vector<double> e, x;
    for (int q = 0; q < 200; ++q) {
      e.push_back(-30.0 * std::log(1.0 - (q + 0.5) / 200.0));
      x.push_back(grid.representative_m(i) * (0.9 + 0.2 * ((q * 7) % 200) / 200.0));
    }
    s.energies_J_per_kg.push_back(e);
    s.diameters_m.push_back(i >= 2 ? x : std::vector<double>{});
  }
  return s;
}

// The measured times of the estimation tests, minutes.
inline const std::vector<double> kTimesMin{0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 15.0};

// Austin truth on a 20-class √2 series (datasets/cases/austin_20.toml's values): a_per_min, alpha,
// mu_um, lambda, phi, gamma, beta, delta.
struct AustinCase {
  ModelDefinition def;
  std::vector<double> truth;
  std::vector<double> feed;
  explicit AustinCase(double mu_um = 2500.0, std::size_t classes = 20) {
    def.model = "austin";
    def.upper_edges_m = geometric_edges(4e-3, std::sqrt(2.0), classes);
    truth = {0.8, 1.2, mu_um, 3.0, 0.55, 0.85, 4.5, 0.0};
    feed.assign(classes, 0.0);
    feed[0] = 0.7;
    feed[1] = 0.3;
  }
};

// Options for noise-free recovery: integration and convergence far below the defaults, which are
// set for noisy data; recovery to 1e-6 needs them.
inline FitOptions tight_options(const std::string& model) {
  FitOptions o;
  o.model = model;
  o.integration.relative_tolerance = 1e-11;
  o.integration.absolute_tolerance = 1e-15;
  o.function_tolerance = 1e-15;
  o.gradient_tolerance = 1e-15;
  o.parameter_tolerance = 1e-12;
  return o;
}

// A synthetic spectrum on `grid`'s breaking classes: exponential contact-work energies (mean 30 J/kg,
// as quantiles), particle diameters spread ±10 % inside the class, 200 particles over 2 s.
inline std::filesystem::path write_synthetic_spectra(const SizeGrid& grid, std::size_t skip_class, const std::string& name) {
  dem::Spectra s;
  s.window_s = 2.0;
  s.bin_edges_J_per_kg = {0.0, 10.0, 100.0};
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    if (i == skip_class) continue;
    dem::ClassSpectrum c;
    c.upper_m = grid.upper_m(i);
    c.lower_m = grid.lower_m(i);
    c.representative_m = grid.representative_m(i);
    c.particles = 200;
    const int impacts = 300;
    for (int q = 0; q < impacts; ++q) {
      const double e = -30.0 * std::log(1.0 - (q + 0.5) / impacts);
      c.contact_work_J_per_kg.push_back(e);
      c.onset_J_per_kg.push_back(0.5 * e);
      c.diameter_m.push_back(grid.representative_m(i) * (0.9 + 0.2 * ((q * 7) % impacts) / impacts));
      c.partner_type.push_back(0);
      c.complete.push_back(1);
    }
    c.impacts = {impacts, 0, 0};
    c.onset_histogram.assign(3 * 2, 0);
    c.work_histogram.assign(3 * 2, 0);
    s.classes.push_back(c);
  }
  const auto path = std::filesystem::temp_directory_path() / name;
  dem::write_spectra_h5(s, path.string());
  return path;
}

}  // namespace millpbm::estimation::testing
