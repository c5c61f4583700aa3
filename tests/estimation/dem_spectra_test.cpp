// The DEM bridge: a spectra.h5 (written by dem/) drives the vogel-peukert fit, whose rates are the
// rates module's, and the DEM comparison; missing classes are an input error.
#include "estimation/dem_spectra.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "src/spectra/spectra.h"
#include "estimation/fit.h"
#include "src/pbm/dem_selection.h"
#include "src/common/input_error.h"
#include "tests/estimation/synthetic.h"

namespace millpbm::estimation {
namespace {

TEST(DemSpectra, VogelPeukertFitFromASpectraFileRecoversTheMaterialAndMatchesTheRatesModule) {
  const auto edges = testing::geometric_edges(4e-3, std::sqrt(2.0), 14);
  const SizeGrid grid = SizeGrid::from_upper_edges(edges);
  const auto path = testing::write_synthetic_spectra(grid, 99, "millpbm_estimation_spectra.h5");
  ModelDefinition def;
  def.model = "vogel-peukert";
  def.upper_edges_m = edges;
  def.spectrum = impact_spectrum(load_spectra(path), grid);
  ParametrisedModel model(def);
  const std::vector<double> truth{0.002, 0.03, 0.55, 0.85, 4.5, 0.0};
  // The model's k_i are the rates module's (form A, each impact's own diameter).
  const ModelInstance inst = model.instantiate(truth);
  const DemRates dem = dem_rates(load_spectra(path), grid, truth[0], truth[1]);
  for (std::size_t i = 0; i + 1 < grid.size(); ++i)
    EXPECT_NEAR(inst.rate_per_s[i] * 60.0, dem.rate_per_min[i], 1e-12 * dem.rate_per_min[i]) << i;
  EXPECT_GT(dem.rate_no_threshold_per_min[0], dem.rate_per_min[0]);  // no threshold: every impact counts
  std::vector<double> feed(14, 0.0);
  feed[0] = 1.0;
  const MeasuredPsd data = testing::synthetic_psd(model, truth, feed, {0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 15.0});
  FitOptions o;
  o.model = "vogel-peukert";
  o.spectrum = def.spectrum;
  o.integration.relative_tolerance = 1e-11;
  o.integration.absolute_tolerance = 1e-15;
  o.function_tolerance = 1e-15;
  o.gradient_tolerance = 1e-15;
  o.parameter_tolerance = 1e-12;
  o.start = {{"f_mat_kg_per_J_m", 0.005}, {"x_w_min_J_m_per_kg", 0.01}};
  const FitResult res = fit(data, o);
  EXPECT_NEAR(res.parameters[0].value, truth[0], 1e-6 * truth[0]);
  EXPECT_NEAR(res.parameters[1].value, truth[1], 1e-6 * truth[1]);
  std::filesystem::remove(path);
}

TEST(DemSpectra, AClassOutsideTheSpectraIsRefusedByNameUnderTheErrorRule) {
  const auto edges = testing::geometric_edges(4e-3, std::sqrt(2.0), 8);
  const SizeGrid grid = SizeGrid::from_upper_edges(edges);
  const auto path = testing::write_synthetic_spectra(grid, 3, "millpbm_estimation_spectra_gap.h5");
  try {
    impact_spectrum(load_spectra(path), grid, ImpactEnergy::kWork, OutsideSpectrum::kError);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model class 4 "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(DemSpectra, FitAndPredictMapSpectraOntoAGridByTheSameRule) {
  // DEM classes on a √2 series, the model grid twice as fine and reaching one DEM class past them,
  // with a gap (DEM class 4 missing): the fit's vogel-peukert k_i must be predict's, class for class,
  // and the classes outside every DEM class are reported as borrowed.
  const auto dem_edges = testing::geometric_edges(4e-3, std::sqrt(2.0), 8);
  const SizeGrid dem_grid = SizeGrid::from_upper_edges(dem_edges);
  const auto path = testing::write_synthetic_spectra(dem_grid, 3, "millpbm_estimation_spectra_rule.h5");
  const auto model_edges = testing::geometric_edges(4e-3, std::pow(2.0, 0.25), 18);
  const SizeGrid grid = SizeGrid::from_upper_edges(model_edges);
  const VogelPeukertMaterial material{0.002, 0.03};
  for (const OutsideSpectrum rule : {OutsideSpectrum::kNearest, OutsideSpectrum::kZero}) {
    const SpectraFile file = load_spectra(path);
    ModelDefinition def;
    def.model = "vogel-peukert";
    def.upper_edges_m = model_edges;
    def.spectrum = impact_spectrum(file, grid, ImpactEnergy::kWork, rule);
    const std::vector<double> values{material.f_mat_kg_per_J_m, material.x_w_min_J_m_per_kg, 0.5, 1.0, 4.0, 0.0};
    const ModelInstance fitted = ParametrisedModel(def).instantiate(values);
    const auto predicted = make_vogel_peukert_selection(grid, file.spectra, material, {}, rule);
    std::vector<double> k(grid.size());
    predicted->rates_per_s(0.0, k);
    const DemRates dem = dem_rates(file, grid, material.f_mat_kg_per_J_m, material.x_w_min_J_m_per_kg,
                                   ImpactEnergy::kWork, rule);
    for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
      EXPECT_NEAR(fitted.rate_per_s[i], k[i], 1e-12 * k[0]) << i;
      EXPECT_NEAR(dem.rate_per_min[i], 60.0 * k[i], 1e-12 * 60.0 * k[0]) << i;
    }
    // Model classes 7, 8 (the gap, x̄ in 1000-1414 um) and 15-17 (below the finest DEM class).
    EXPECT_EQ(classes_outside_spectra(file, grid), (std::vector<std::size_t>{6, 7, 14, 15, 16}));
    if (rule == OutsideSpectrum::kZero) {
      EXPECT_EQ(k[6], 0.0);
    } else {
      EXPECT_GT(k[6], 0.0);
      EXPECT_GT(k[16], 0.0);
      // Nearest on a log scale: class 7 (x̄ 1297 um) borrows from DEM 1414-2000 um (stored class 2),
      // class 8 (x̄ 1090 um) from 707-1000 um (stored class 3, DEM class 4 being absent), 15-17
      // from the finest.
      const SpectrumAssignment a = assign_spectra(file.spectra, grid, rule);
      EXPECT_EQ(a.dem_class[6], 2);
      EXPECT_EQ(a.dem_class[7], 3);
      EXPECT_EQ(a.dem_class[16], 5);
    }
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace millpbm::estimation
