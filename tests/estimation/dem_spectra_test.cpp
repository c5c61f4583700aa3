// The DEM bridge: a spectra.h5 (written by dem/) drives the vogel-peukert fit, whose rates are the
// rates module's, and the DEM comparison; missing classes are an input error.
#include "estimation/dem_spectra.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "dem/spectra.h"
#include "estimation/fit.h"
#include "src/input_error.h"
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
  def.spectrum = read_impact_spectrum(path, grid);
  ParametrisedModel model(def);
  const std::vector<double> truth{0.002, 0.03, 0.55, 0.85, 4.5, 0.0};
  // The model's k_i are the rates module's (form A, each impact's own diameter).
  const ModelInstance inst = model.instantiate(truth);
  const DemRates dem = dem_rates(path, grid, truth[0], truth[1]);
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

TEST(DemSpectra, AClassWithoutImpactsIsAnInputErrorNamingIt) {
  const auto edges = testing::geometric_edges(4e-3, std::sqrt(2.0), 8);
  const SizeGrid grid = SizeGrid::from_upper_edges(edges);
  const auto path = testing::write_synthetic_spectra(grid, 3, "millpbm_estimation_spectra_gap.h5");
  try {
    read_impact_spectrum(path, grid);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model class(es) 4 ("), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace millpbm::estimation
