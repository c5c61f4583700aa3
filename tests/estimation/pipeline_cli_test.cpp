// The whole chain through the command line, as a user runs it: DEM spectra -> `millpbm rates` ->
// `millpbm predict` with the vogel-peukert selection -> `millpbm fit --model vogel-peukert --spectra`
// on predict's psd.h5, which must give back the material constants the prediction was made with.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "tests/estimation/synthetic.h"

namespace fs = std::filesystem;
using namespace millpbm;

namespace {

int run(const std::string& args, std::string* output = nullptr) {
  FILE* pipe = popen((std::string(MILLPBM_EXECUTABLE) + " " + args + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t got = fread(buf, 1, sizeof buf, pipe)) out.append(buf, got);
  const int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// column name -> values of a CSV file
std::map<std::string, std::vector<std::string>> read_csv(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  // '#' lines above the header (params.csv's provenance, issue 19) are skipped, as every reader does.
  while (std::getline(in, line) && !line.empty() && line[0] == '#') {
  }
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) names.push_back(cell);
  std::map<std::string, std::vector<std::string>> out;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::size_t k = 0;
    for (std::string cell; std::getline(s, cell, ','); ++k) out[names.at(k)].push_back(cell);
  }
  return out;
}

}  // namespace

TEST(Pipeline, DemSpectraToRatesToPredictionToFitGivesBackTheMaterialConstants) {
  const fs::path dir = fs::temp_directory_path() / ("millpbm_pipeline_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto edges = estimation::testing::geometric_edges(4e-3, std::sqrt(2.0), 14);
  const SizeGrid grid = SizeGrid::from_upper_edges(edges);
  const fs::path spectra = estimation::testing::write_synthetic_spectra(grid, 99, "millpbm_pipeline_spectra.h5");
  fs::rename(spectra, dir / "spectra.h5");
  const double f_mat = 0.002, x_w_min = 0.03;
  std::ofstream(dir / "material.toml") << "f_mat_kg_per_J_m = " << f_mat << "\nx_w_min_J_m_per_kg = " << x_w_min << "\n";
  std::ofstream(dir / "case.toml") << "[grid]\ntop_um = 4000\nratio = 1.4142135623730951\nclasses = 14\n"
                                   << "[selection]\nmodel = \"vogel-peukert\"\nspectra = \"spectra.h5\"\n"
                                   << "f_mat_kg_per_J_m = " << f_mat << "\nx_w_min_J_m_per_kg = " << x_w_min << "\n"
                                   << "[breakage]\nmodel = \"austin\"\nphi = 0.55\ngamma = 0.85\nbeta = 4.5\n"
                                   << "[feed]\nmass_fraction = [1.0]\n"
                                   << "[output]\ntimes_min = [0, 0.5, 1, 2, 4, 8, 15]\n";
  std::string out;
  ASSERT_EQ(run("rates " + (dir / "spectra.h5").string() + " " + (dir / "material.toml").string() + " --out " +
                    (dir / "rates").string(),
                &out),
            0)
      << out;
  ASSERT_EQ(run("predict " + (dir / "case.toml").string() + " --out " + (dir / "pred").string() +
                    " --rtol 1e-11 --atol 1e-15",
                &out),
            0)
      << out;
  // predict's k_i are the rates command's: the model classes are the DEM classes, so each impact
  // uses its particle's own diameter in both.
  const auto rates = read_csv(dir / "rates" / "dem_rates.csv");
  const auto psd = read_csv(dir / "pred" / "psd.csv");
  ASSERT_EQ(rates.at("rate_per_s").size(), 13u);
  // m_1(t) = exp(−k_1 t) for a feed in class 1, which only breaks out of.
  const double t = 60.0 * std::stod(psd.at("time_min")[14]);  // psd.csv is in minutes
  const double m1 = std::stod(psd.at("mass_fraction")[14]);
  EXPECT_NEAR(-std::log(m1) / t, std::stod(rates.at("rate_per_s")[0]), 1e-8 * std::stod(rates.at("rate_per_s")[0]));

  // The vogel-peukert fit of a prediction's psd.h5 with the same spectra, from a start away from the
  // truth; returns the fitted values by name.
  auto fit_vogel_peukert = [&](const std::string& prediction, const std::string& folder) {
    std::map<std::string, double> value;
    const int rc = run("fit " + (dir / prediction / "psd.h5").string() + " --model vogel-peukert --spectra " +
                           (dir / "spectra.h5").string() +
                           " --absolute-error 1e-4 --rtol 1e-11 --atol 1e-15 --start f_mat_kg_per_J_m=0.005"
                           " --start x_w_min_J_m_per_kg=0.01 --out " + (dir / folder).string(),
                       &out);
    EXPECT_EQ(rc, 0) << out;
    if (rc != 0) return value;
    const auto params = read_csv(dir / folder / "params.csv");
    for (std::size_t k = 0; k < params.at("name").size(); ++k)
      value[params.at("name")[k]] = std::stod(params.at("value")[k]);
    return value;
  };
  auto value = fit_vogel_peukert("pred", "fit");
  ASSERT_TRUE(value.count("phi")) << out;
  // Noise-free data, integration at rtol 1e-11: the fit is limited by Ceres' stopping tolerances
  // (1e-10 on the relative cost change), which leaves the parameters good to about 1e-5.
  EXPECT_NEAR(value.at("f_mat_kg_per_J_m"), f_mat, 1e-4 * f_mat);
  EXPECT_NEAR(value.at("x_w_min_J_m_per_kg"), x_w_min, 1e-4 * x_w_min);
  EXPECT_NEAR(value.at("phi"), 0.55, 1e-4);

  // A grid twice as fine as the DEM classes: predict and fit map the spectra onto it by the same
  // rule (each fine class takes its DEM class's impacts at its own x̄), so the fit still gives back
  // the material constants, and says nothing about borrowed classes (all lie inside the DEM's).
  std::ofstream(dir / "fine.toml") << "[grid]\ntop_um = 4000\nratio = 1.189207115002721\nclasses = 27\n"
                                   << "[selection]\nmodel = \"vogel-peukert\"\nspectra = \"spectra.h5\"\n"
                                   << "f_mat_kg_per_J_m = " << f_mat << "\nx_w_min_J_m_per_kg = " << x_w_min << "\n"
                                   << "[breakage]\nmodel = \"austin\"\nphi = 0.55\ngamma = 0.85\nbeta = 4.5\n"
                                   << "[feed]\nmass_fraction = [0.5, 0.5]\n"
                                   << "[output]\ntimes_min = [0, 0.5, 1, 2, 4, 8, 15]\n";
  ASSERT_EQ(run("predict " + (dir / "fine.toml").string() + " --out " + (dir / "pred_fine").string() +
                    " --rtol 1e-11 --atol 1e-15",
                &out),
            0)
      << out;
  value = fit_vogel_peukert("pred_fine", "fit_fine");
  ASSERT_TRUE(value.count("f_mat_kg_per_J_m")) << out;
  EXPECT_EQ(out.find("outside every DEM feed class"), std::string::npos) << out;
  EXPECT_NEAR(value.at("f_mat_kg_per_J_m"), f_mat, 1e-4 * f_mat);
  EXPECT_NEAR(value.at("x_w_min_J_m_per_kg"), x_w_min, 1e-4 * x_w_min);
  fs::remove_all(dir);
}

namespace millpbm {
namespace {

TEST(Pipeline, AFreeBFitForecastsThroughPredictParams) {
  // A mono-size feed, noise-free (synthetic): fit the nonparametric B (free-b), then forecast with
  // `predict --params` on the same grid. The forecast must reproduce the data the fit was made to,
  // which needs predict to rebuild b from the B_i1 rows of params.csv.
  const fs::path dir = fs::temp_directory_path() / ("millpbm_pipeline_free_b_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string grid = "[grid]\ntop_um = 4000\nratio = 1.4142135623730951\nclasses = 12\n";
  std::ofstream(dir / "case.toml") << grid
                                   << "[selection]\nmodel = \"austin\"\na_per_min = 0.8\nalpha = 1.2\nmu_um = 2500\n"
                                   << "lambda = 3.0\n[breakage]\nmodel = \"austin\"\nphi = 0.55\ngamma = 0.85\n"
                                   << "beta = 4.5\n[feed]\nmass_fraction = [1.0]\n"
                                   << "[output]\ntimes_min = [0, 0.5, 1, 2, 4, 8, 15]\n";
  std::string out;
  ASSERT_EQ(run("predict " + (dir / "case.toml").string() + " --out " + (dir / "data").string() +
                    " --rtol 1e-11 --atol 1e-15",
                &out),
            0)
      << out;
  ASSERT_EQ(run("fit " + (dir / "data" / "psd.h5").string() + " --model free-b --absolute-error 1e-4 --rtol 1e-11 " +
                    "--atol 1e-15 --out " + (dir / "fit").string(),
                &out),
            0)
      << out;
  ASSERT_EQ(run("predict " + (dir / "case.toml").string() + " --params " + (dir / "fit" / "params.csv").string() +
                    " --out " + (dir / "forecast").string() + " --rtol 1e-11 --atol 1e-15",
                &out),
            0)
      << out;
  const auto data = read_csv(dir / "data" / "psd.csv");
  const auto forecast = read_csv(dir / "forecast" / "psd.csv");
  ASSERT_EQ(data.at("mass_fraction").size(), forecast.at("mass_fraction").size());
  double worst = 0.0;
  for (std::size_t r = 0; r < data.at("mass_fraction").size(); ++r)
    worst = std::max(worst, std::abs(std::stod(data.at("mass_fraction")[r]) - std::stod(forecast.at("mass_fraction")[r])));
  // params.csv keeps the exact values and the fit converges to about 1e-6 relative.
  EXPECT_LT(worst, 1e-5);
  // On another grid the fitted B cannot apply: an input error that names params.csv, not the case.
  std::ofstream(dir / "other.toml") << "[grid]\ntop_um = 4000\nratio = 1.4142135623730951\nclasses = 14\n"
                                    << "[selection]\nmodel = \"austin\"\na_per_min = 0.8\nalpha = 1.2\n"
                                    << "mu_um = 2500\nlambda = 3.0\n[breakage]\nmodel = \"austin\"\nphi = 0.55\n"
                                    << "gamma = 0.85\nbeta = 4.5\n[feed]\nmass_fraction = [1.0]\n"
                                    << "[output]\ntimes_min = [0, 1]\n";
  EXPECT_EQ(run("predict " + (dir / "other.toml").string() + " --params " + (dir / "fit" / "params.csv").string() +
                    " --out " + (dir / "other").string(),
                &out),
            2);
  EXPECT_NE(out.find("params.csv: the B_<i>_1 of a free-b fit do not fit the case's grid"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "other"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace millpbm

namespace millpbm {
namespace {

TEST(Pipeline, SpectraOutsideTheDemClassesAreRefusedOnAskingAndReportedOtherwise) {
  // DEM spectra missing class 4 (a gap); the data on the same grid. `--spectra-outside error`
  // refuses the fit naming the file and the class (exit 2, nothing written); the default rule fits
  // and says which classes borrowed a spectrum.
  const fs::path dir = fs::temp_directory_path() / ("millpbm_pipeline_outside_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto edges = estimation::testing::geometric_edges(4e-3, std::sqrt(2.0), 10);
  const SizeGrid grid = SizeGrid::from_upper_edges(edges);
  const fs::path spectra = estimation::testing::write_synthetic_spectra(grid, 3, "millpbm_pipeline_gap.h5");
  fs::rename(spectra, dir / "spectra.h5");
  std::ofstream(dir / "case.toml") << "[grid]\ntop_um = 4000\nratio = 1.4142135623730951\nclasses = 10\n"
                                   << "[selection]\nmodel = \"vogel-peukert\"\nspectra = \"spectra.h5\"\n"
                                   << "f_mat_kg_per_J_m = 0.002\nx_w_min_J_m_per_kg = 0.03\n"
                                   << "[breakage]\nmodel = \"austin\"\nphi = 0.55\ngamma = 0.85\nbeta = 4.5\n"
                                   << "[feed]\nmass_fraction = [1.0]\n"
                                   << "[output]\ntimes_min = [0, 0.5, 1, 2, 4, 8, 15]\n";
  std::string out;
  ASSERT_EQ(run("predict " + (dir / "case.toml").string() + " --out " + (dir / "pred").string(), &out), 0) << out;
  const std::string fit = "fit " + (dir / "pred" / "psd.h5").string() + " --model vogel-peukert --spectra " +
                          (dir / "spectra.h5").string() + " --absolute-error 1e-4 --out ";
  EXPECT_EQ(run(fit + (dir / "refused").string() + " --spectra-outside error", &out), 2) << out;
  EXPECT_NE(out.find((dir / "spectra.h5").string()), std::string::npos) << out;
  EXPECT_NE(out.find("model class 4 "), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "refused"));
  ASSERT_EQ(run(fit + (dir / "nearest").string(), &out), 0) << out;
  // One line however many classes (issue 19): the count and the runs of classes with their sizes.
  EXPECT_NE(out.find("1 of the 9 breaking model classes (4 (1000-1414.21 µm)) lie outside every DEM feed class"),
            std::string::npos)
      << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace millpbm
