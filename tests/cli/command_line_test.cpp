// Checks of the command line that hold for every command (app/cli/shell.cpp): `--out ""` is a
// clean exit-2 error naming the option; PETSc options go only to `predict --solver petsc`, which
// refuses those it never used; a message of several lines has the prefix on every line.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/dem/dem_test_util.h"
#include "tests/pbm/austin_case.h"

namespace fs = std::filesystem;

namespace {

struct RunResult {
  int exit_code;
  std::string output;
};

RunResult run(const std::string& args) {
  const std::string cmd = std::string(MILLPBM_EXECUTABLE) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t got = fread(buf, 1, sizeof buf, pipe)) out.append(buf, got);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class CommandLine : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("millpbm_cmdline_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    case_ = dir_ / "case.toml";
    std::ofstream(case_) << millpbm::test::kAustinCaseToml;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, case_;
};

const std::string kSource = MILLPBM_SOURCE_DIR;

// Every command that writes a folder, with arguments that are otherwise complete.
std::vector<std::string> commands_with_out(const fs::path& case_file) {
  return {"predict " + case_file.string(),
          "dem " + kSource + "/datasets/mills/lab_mill.toml",
          "impacts " + kSource + "/datasets/mills/lab_mill.toml",
          "rates " + kSource + "/datasets/mills/lab_mill.toml " + kSource + "/datasets/materials/lab_mill_illustrative.toml",
          "fit " + kSource + "/datasets/psd/austin_30_synthetic.csv",
          "study " + kSource + "/datasets/studies/ball_size.toml"};
}

TEST_F(CommandLine, AnEmptyOutIsRefusedByEveryCommandNamingTheOption) {
  for (const std::string& c : commands_with_out(case_)) {
    for (const std::string& out : {std::string("--out ''"), std::string("--out=")}) {
      const RunResult r = run(c + " " + out);
      EXPECT_EQ(r.exit_code, 2) << c << " " << out << "\n" << r.output;
      EXPECT_NE(r.output.find("option --out: expected a folder name, found an empty string"), std::string::npos)
          << c << "\n" << r.output;
      EXPECT_EQ(r.output.find("filesystem error"), std::string::npos) << r.output;
    }
  }
}

TEST_F(CommandLine, PetscOptionsAreRefusedByCommandsThatDoNotReadThem) {
  const RunResult r = run("fit " + kSource + "/datasets/psd/austin_30_synthetic.csv --out " + (dir_ / "f").string() +
                          " -ts_monitor");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("PETSc option -ts_monitor: PETSc options are read only by `millpbm predict --solver petsc`, "
                          "not by `millpbm fit`"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "f"));
  const RunResult p = run("predict " + case_.string() + " --out " + (dir_ / "p").string() + " -ts_monitor");
  EXPECT_EQ(p.exit_code, 2) << p.output;
  EXPECT_NE(p.output.find("need --solver petsc"), std::string::npos) << p.output;
}

TEST_F(CommandLine, UnusedPetscOptionsAreAnErrorNamingThem) {
  if (!MILLPBM_TEST_PETSC) GTEST_SKIP() << "built without PETSc";
  const fs::path out = dir_ / "p";
  const RunResult bad = run("predict " + case_.string() + " --out " + out.string() +
                            " --solver petsc -ts_monitr -ts_type bdf -ksp_typ gmres");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("millpbm: error: command line: PETSc options -ksp_typ, -ts_monitr never used by the solve"),
            std::string::npos)
      << bad.output;
  EXPECT_EQ(bad.output.find("-ts_type"), std::string::npos) << bad.output;  // used: not named
  EXPECT_FALSE(fs::exists(out));                                            // nothing half-written
  // Options the solve reads, and one PETSc reads at exit, pass.
  const RunResult good = run("predict " + case_.string() + " --out " + out.string() +
                             " --solver petsc -ts_type bdf -ts_bdf_order 3 -snes_max_it 20 -options_left");
  EXPECT_EQ(good.exit_code, 0) << good.output;
  EXPECT_TRUE(fs::exists(out / "psd.csv"));
}

TEST_F(CommandLine, EveryLineOfAMessageCarriesThePrefix) {
  std::string text = millpbm::test::kAustinCaseToml;
  text.replace(text.find("a_per_min = 0.8"), 15, "a_per_mn = 0.8");
  std::ofstream(case_) << text;
  const RunResult r = run("predict " + case_.string() + " --out " + (dir_ / "p").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("millpbm: error: " + case_.string() +
                          ":7: unknown key 'a_per_mn' in [selection]; did you mean 'a_per_min'?\n"
                          "millpbm: error: " + case_.string() + ":5: missing key 'selection.a_per_min'"),
            std::string::npos)
      << r.output;
}

// The files of a command's output set, as it lists them (DIR/.millpbm-<command>.files).
std::vector<std::string> files_of(const fs::path& dir, const std::string& command) {
  std::ifstream in(dir / (".millpbm-" + command + ".files"));
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

void expect_named_in_help(const std::string& command, const std::vector<std::string>& files) {
  const std::string help = run(command + " --help").output;
  EXPECT_FALSE(files.empty()) << command;
  for (const std::string& f : files) {
    // A file in a sub-folder (vtk/particles_..., variant_1/...) is named by its folder.
    const std::string name = f.find('/') == std::string::npos ? f : f.substr(0, f.find('/') + 1);
    EXPECT_NE(help.find(name), std::string::npos) << "millpbm " << command << " --help does not name " << name;
  }
}

// Every file a command writes is named in its --help: the output sets of real runs (predict with a
// sieve grid, fit with --compare-kinetics, a tiny DEM run with the impact table and VTK, impacts,
// rates in both forms), and by name the files of runs too long for a test.
TEST_F(CommandLine, EveryCommandsHelpNamesEveryFileItWrites) {
  std::ofstream(case_) << millpbm::test::kAustinCaseToml << "sieve_upper_um = [4000, 1000, 250]\n";
  RunResult r = run("predict " + case_.string() + " --out " + (dir_ / "p").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> predicted = files_of(dir_ / "p", "predict");
  EXPECT_NE(std::find(predicted.begin(), predicted.end(), "psd_sieve.csv"), predicted.end());
  expect_named_in_help("predict", predicted);

  r = run("fit " + kSource + "/datasets/psd/austin_30_synthetic.csv --relative-error 0.01 --no-profile-intervals "
          "--compare-kinetics --out " + (dir_ / "f").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> fitted = files_of(dir_ / "f", "fit");
  EXPECT_NE(std::find(fitted.begin(), fitted.end(), "kinetics.csv"), fitted.end());
  expect_named_in_help("fit", fitted);
  // A dimensionless value prints no unit "1" after it ("alpha 1.20387 –").
  const std::size_t alpha = r.output.find("\n  alpha ");
  ASSERT_NE(alpha, std::string::npos) << r.output;
  const std::string line = r.output.substr(alpha + 1, r.output.find('\n', alpha + 1) - alpha - 1);
  EXPECT_NE(line.find(" – "), std::string::npos) << line;
  EXPECT_EQ(line.find(" 1 "), std::string::npos) << line;

  const fs::path mill = dir_ / "tiny.toml";
  std::ofstream(mill) << millpbm::dem::testing::tiny_lab_mill_text(
      kSource, 0.02, 0.02, "[spectra]\nraw_impacts = true\nimpact_table = true\n", "vtk_interval_s = 0.01");
  r = run("dem " + mill.string() + " --out " + (dir_ / "d").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> dem = files_of(dir_ / "d", "dem");
  EXPECT_NE(std::find(dem.begin(), dem.end(), "impacts.csv"), dem.end());
  expect_named_in_help("dem", dem);
  // [breakage] (psd_dem.*) and --engine liggghts take minutes or LIGGGHTS: named by name.
  expect_named_in_help("dem", {"psd_dem.csv", "psd_dem.h5", "liggghts/", "vtk/"});

  r = run("impacts " + (dir_ / "d" / "impacts.csv").string() + " --mill " + mill.string() + " --out " +
          (dir_ / "i").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_named_in_help("impacts", files_of(dir_ / "i", "impacts"));

  const std::string material = kSource + "/datasets/materials/lab_mill_illustrative.toml";
  for (const std::string form : {"A", "sequence"}) {
    const fs::path out = dir_ / ("r" + form);
    r = run("rates " + (dir_ / "d" / "spectra.h5").string() + " " + material + " --form " + form + " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    expect_named_in_help("rates", files_of(out, "rates"));
  }
  // A study runs DEMs for minutes: its files by name (app/study/study_runner.cpp).
  expect_named_in_help("study", {"variant_", "study.csv", "report.html", "evolution.csv"});
}

// The value column of params.csv, by name ('#' lines and the header skipped).
std::vector<std::string> param_values(const fs::path& params) {
  std::ifstream in(params);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("name,", 0) == 0) continue;
    const std::size_t a = line.find(','), b = line.find(',', a + 1);
    out.push_back(line.substr(0, b));
  }
  return out;
}

// Data without a t = 0 column (the shipped table with every time 5 min later): refused with the
// hint, and with --feed-from-first-time fitted to the same parameters as the table itself, the
// shift said on stderr. (The times are multiples of 30 s, so the shift back is exact.)
TEST_F(CommandLine, FeedFromFirstTimeFitsDataWithoutATimeZeroColumn) {
  std::ifstream in(kSource + "/datasets/psd/austin_30_synthetic.csv");
  std::string text, line;
  while (std::getline(in, line)) {
    if (line.rfind("upper_um,", 0) == 0)
      line = "upper_um,lower_um,t_5_min,t_5.5_min,t_6_min,t_7_min,t_9_min,t_13_min,t_20_min,t_35_min";
    text += line + "\n";
  }
  const fs::path late = dir_ / "late.csv";
  std::ofstream(late) << text;
  const std::string common = " --relative-error 0.01 --no-profile-intervals --out ";
  const RunResult refused = run("fit " + late.string() + common + (dir_ / "r").string());
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("--feed-from-first-time takes the earliest measured time as the feed"), std::string::npos)
      << refused.output;
  const RunResult shifted = run("fit " + late.string() + " --feed-from-first-time" + common + (dir_ / "s").string());
  ASSERT_EQ(shifted.exit_code, 0) << shifted.output;
  EXPECT_NE(shifted.output.find("millpbm: warning: " + late.string() +
                                ": no t = 0 column: the earliest measured time, 5 min, is the feed"),
            std::string::npos)
      << shifted.output;
  const RunResult plain = run("fit " + kSource + "/datasets/psd/austin_30_synthetic.csv" + common + (dir_ / "p").string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const std::vector<std::string> a = param_values(dir_ / "s" / "params.csv"), b = param_values(dir_ / "p" / "params.csv");
  ASSERT_GE(a.size(), 7u);
  EXPECT_EQ(a, b);
}

}  // namespace
