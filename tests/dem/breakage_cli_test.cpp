// `millpbm dem` with [breakage] (issue 9): bad keys → exit 2, the file and the key named, nothing
// written; a short run writes psd_dem.csv in the fit's class-table format (each time summing to 1)
// and psd_dem.h5, and `millpbm fit` reads psd_dem.csv as it is.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/dem/cli_run.h"

namespace {

namespace fs = std::filesystem;

using Result = millpbm::test::CliResult;

Result run(const std::string& args) { return millpbm::test::run_millpbm(args); }

std::string read_file(const std::string& path) { return millpbm::test::read_text_file(path); }

fs::path test_dir() {
  const fs::path d = fs::temp_directory_path() /
                     ("millpbm_breakage_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
                      "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

const std::string kExperiments = std::string(MILLPBM_SOURCE_DIR) + "/datasets/experiments/";

// mill_low.toml + breakage_work.toml with substitutions, written into the test's folder.
std::string breakage_mill(const std::string& name, const std::vector<std::pair<std::string, std::string>>& subs) {
  std::string text = read_file(kExperiments + "mill_low.toml") + read_file(kExperiments + "breakage_work.toml");
  for (const auto& [from, to] : subs) {
    const auto pos = text.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    if (pos != std::string::npos) text.replace(pos, from.size(), to);
  }
  const std::string path = (test_dir() / (name + ".toml")).string();
  std::ofstream(path) << text;
  return path;
}

TEST(BreakageCli, BadBreakageKeysExitTwoNameFileAndKeyAndWriteNothing) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"f_mat_kg_per_J_m = 500.0", "f_mat_kg_per_J_m = -500.0"},
      {"[2380, 2000, 1680", "[2380, 1680, 2000"},
      {"phi = 0.5", "phi = 2"},
      {"gamma = 1.0", "gamma = 0"},
      {"min_diameter_m = 1.0e-3", "min_diameter_m = 5.0e-3"},
  };
  const std::vector<std::string> keys = {"breakage.f_mat_kg_per_J_m", "breakage.psd_upper_um", "breakage.phi",
                                         "breakage.gamma", "breakage.min_diameter_m"};
  for (std::size_t k = 0; k < bad.size(); ++k) {
    const std::string mill = breakage_mill("bad" + std::to_string(k), {bad[k]});
    const fs::path out = test_dir() / "out_never";
    const Result r = run("dem " + mill + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(mill), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("'" + keys[k] + "'"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << "nothing may be written on bad input";
    EXPECT_FALSE(fs::exists(out.string() + ".checkpoint.bin"));
  }
}

TEST(BreakageCli, ShortRunWritesPsdTablesThatTheFitReads) {
  const std::string mill = breakage_mill("short", {{"settle_s = 0.3", "settle_s = 0.05"},
                                                   {"record_s = 1.0", "record_s = 0.04"},
                                                   {"f_mat_kg_per_J_m = 500.0", "f_mat_kg_per_J_m = 20000.0"},
                                                   {"psd_interval_s = 0.1", "psd_interval_s = 0.015"}});
  const fs::path out = test_dir() / "out";
  fs::remove_all(out);
  Result r = run("dem " + mill + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("breakage:"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(out / "psd_dem.h5"));
  std::istringstream csv(read_file((out / "psd_dem.csv").string()));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "# quantity: retained_fraction");
  while (std::getline(csv, line) && line[0] == '#') {
  }
  // 0, 0.015, 0.03 and the end of the 0.04 s window.
  EXPECT_EQ(line, "upper_um,lower_um,t_0_s,t_0.015_s,t_0.03_s,t_0.04_s");
  std::vector<double> sums(4, 0.0);
  int rows = 0;
  double top_at_end = 0.0;
  std::string last_row;
  while (std::getline(csv, line)) {
    last_row = line;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 6u) << line;
    for (int t = 0; t < 4; ++t) sums[t] += v[2 + t];
    if (rows == 0) {
      EXPECT_EQ(v[0], 2380.0);
      EXPECT_EQ(v[2], 1.0);  // the feed is all in the top class
      top_at_end = v[5];
    }
    ++rows;
  }
  EXPECT_EQ(rows, 6);
  EXPECT_EQ(last_row.substr(0, 7), "1000,0,");
  for (double s : sums) EXPECT_NEAR(s, 1.0, 1e-10);
  EXPECT_LT(top_at_end, 1.0) << "something must have broken";
  r = run("fit " + (out / "psd_dem.csv").string() + " --model free-k --out " + (out / "fit").string() + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "fit" / "k_fit.csv")) << r.output;
}

TEST(BreakageCli, UfrjMillRunsBreaksAndSaysItsModel) {
  const std::string mill =
      breakage_mill("ufrj", {{"settle_s = 0.3", "settle_s = 0.05"},
                             {"record_s = 1.0", "record_s = 0.04"},
                             {"f_mat_kg_per_J_m = 500.0\nx_w_min_J_m_per_kg = 1.0e-5\n",
                              "model = \"ufrj\"\ne_inf_J_per_kg = 0.05\nd0_m = 1.0e-3\nphi_size = 0.8\nsigma_ln = 0.8\n"
                              "e_max_ratio = 8.0\ngamma_damage = 3.0\n"},
                             {"psd_interval_s = 0.1", "psd_interval_s = 0.02"}});
  const fs::path out = test_dir() / "out";
  fs::remove_all(out);
  Result r = run("dem " + mill + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ufrj: "), std::string::npos) << r.output;
  const std::string csv = read_file((out / "psd_dem.csv").string());
  EXPECT_NE(csv.find("# breakage model: ufrj (E_inf 0.05 J/kg"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("# breakage events: 0\n"), std::string::npos) << "something must have broken: " << csv;
  r = run("fit " + (out / "psd_dem.csv").string() + " --model free-k --out " + (out / "fit").string() + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // A UFRJ key with a bad value: exit 2, the key named, nothing written.
  const std::string bad = breakage_mill("ufrj_bad", {{"f_mat_kg_per_J_m = 500.0\nx_w_min_J_m_per_kg = 1.0e-5\n",
                                                      "model = \"ufrj\"\ne_inf_J_per_kg = 0.05\nd0_m = 1.0e-3\n"
                                                      "phi_size = 0.8\nsigma_ln = 0.8\ne_max_ratio = 0.5\n"
                                                      "gamma_damage = 3.0\n"}});
  const fs::path never = test_dir() / "never";
  r = run("dem " + bad + " --out " + never.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'breakage.e_max_ratio'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(never));
}

}  // namespace
