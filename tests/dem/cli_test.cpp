// `millpbm dem` and `millpbm rates` on bad input: exit code 2, a one-line message naming the file
// and the key, and nothing written; and `millpbm dem` under faults (Ctrl-C, a refused restart):
// the output folder as it was, a side checkpoint that resumes the run. Runs the real executable.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/dem/cli_run.h"
#include "tests/dem/dem_test_util.h"

namespace {

// A folder of this test's own: ctest runs the tests of this file in parallel processes.
std::filesystem::path unique_dir(const std::string& name) {
  return std::filesystem::temp_directory_path() / (name + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                                      std::to_string(::getpid()));
}

namespace fs = std::filesystem;

using Result = millpbm::test::CliResult;

Result run(const std::string& args) { return millpbm::test::run_millpbm(args); }

std::string read_file(const std::string& path) { return millpbm::test::read_text_file(path); }

const std::string kLabMill = std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml";

// Writes the lab mill with one textual substitution into a temp file.
std::string mutated(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = read_file(kLabMill);
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  const fs::path dir = unique_dir("millpbm_dem_cli_test");
  fs::create_directories(dir);
  const std::string path = (dir / (name + ".toml")).string();
  std::ofstream(path) << text;
  return path;
}

void expect_refused(const std::string& mill, const std::string& key_pattern) {
  const fs::path out = unique_dir("millpbm_dem_cli_test") / "out_never";
  fs::remove_all(out);
  const Result r = run("dem " + mill + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(mill), std::string::npos) << "message must name the file: " << r.output;
  EXPECT_TRUE(std::regex_search(r.output, std::regex(key_pattern)))
      << "expected key " << key_pattern << ": " << r.output;
  EXPECT_FALSE(fs::exists(out)) << "nothing may be written on bad input";
}

// `millpbm impacts`: a good table gives DIR/spectra.h5 that `millpbm rates` reads; a bad row exits 2
// with file:line:column and writes nothing.
TEST(ImpactsCli, ImportsATableAndRefusesABadRowWritingNothing) {
  const fs::path dir = unique_dir("millpbm_impacts_cli_test");
  fs::create_directories(dir);
  const std::string header =
      "# window_s: 0.5\n# particles: 1125\n# balls: 625\n# class_particles: 500\n"
      "time_s,particle,diameter_m,partner_type,normal_speed_m_per_s,reduced_mass_kg,contact_work_J_per_kg\n";
  const std::string good = (dir / "good.csv").string(), bad = (dir / "bad.csv").string();
  std::ofstream(good) << header << "0.1,3,0.001,ball,2.0,1.2e-6,5.5\n0.2,4,0.001,wall,1.0,1.3e-6,0.25\n";
  std::ofstream(bad) << header << "0.1,3,0.001,ball,2.0,1.2e-6,5.5\n0.2,4,0.001,wall,1.0,heavy,0.25\n";
  const fs::path out = dir / "out";
  const Result ok = run("impacts " + good + " --mill " + kLabMill + " --out " + out.string());
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_TRUE(fs::exists(out / "spectra.h5"));
  const Result rates = run("rates " + (out / "spectra.h5").string() + " " + std::string(MILLPBM_SOURCE_DIR) +
                           "/datasets/materials/lab_mill_illustrative.toml --out " + (dir / "rates").string());
  EXPECT_EQ(rates.exit_code, 0) << rates.output;
  const fs::path never = dir / "never";
  const Result r = run("impacts " + bad + " --mill " + kLabMill + " --out " + never.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(bad + ":7:22: reduced_mass_kg: expected a reduced mass in kg (> 0), found 'heavy'"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(never));
  fs::remove_all(dir);
}

TEST(DemCli, MissingKeyIsRefused) {
  expect_refused(mutated("missing", "diameter_m = 0.10\n", ""), "drum\\.diameter_m");
}
TEST(DemCli, MisspeltKeyIsRefused) {
  // The misspelt key is named first, with the nearest name; the key it leaves missing follows.
  expect_refused(mutated("typo", "length_m = 0.05", "lenght_m = 0.05"),
                 "unknown key 'lenght_m' in \\[drum\\]; did you mean 'length_m'\\?");
  expect_refused(mutated("typo2", "facets = 64", "facets = 64\nfacet = 64"), "unknown key 'facet' in \\[drum\\]");
}
TEST(DemCli, UndefinedMaterialIsRefused) {
  expect_refused(
      mutated("material", "material = \"steel\"\ndiameter_m = 0.006", "material = \"iron\"\ndiameter_m = 0.006"),
      "balls\\.material.*iron");
}
TEST(DemCli, UndefinedPairIsRefused) {
  expect_refused(mutated("pair", "pair = [\"glass\", \"glass\"]", "pair = [\"steel\", \"steel\"]"),
                 "interactions.*glass.*glass.*not defined");
}
TEST(DemCli, BallsThatCannotFitAreRefused) {
  expect_refused(mutated("fit", "count = 625", "count = 2500"), "balls\\.count");
}
TEST(DemCli, FillingAbove100PercentIsRefused) {
  expect_refused(mutated("filling", "count = 625", "filling_J = 1.2"), "balls\\.filling_J.*100");
}
TEST(DemCli, TimeStepAboveStableLimitIsRefusedWithTheNumbers) {
  const std::string mill = mutated("dt", "dt_s = 1.5e-6", "dt_s = 5e-6");
  expect_refused(mill, "run\\.dt_s.*5e-06.*stable dt 1\\.78");
}

TEST(RatesCli, MissingMaterialKeyIsRefused) {
  const fs::path dir = unique_dir("millpbm_dem_cli_test");
  fs::create_directories(dir);
  const std::string mat = (dir / "bad_material.toml").string();
  std::ofstream(mat) << "f_mat_kg_per_J_m = 1.0\n";
  const fs::path out = dir / "rates_never";
  fs::remove_all(out);
  // Any file serves as spectra: the spectra file is checked first and must be refused too.
  Result r = run("rates " + mat + " " + mat + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("not an HDF5 file"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

namespace {

// A tiny mill end to end: `millpbm dem` writes spectra.h5 (and nothing half-written: no .tmp
// files left), `millpbm rates` writes dem_rates.csv with exactly the issue's columns, class 1 first.
TEST(DemCli, TinyMillRunsEndToEndAndRatesCsvHasTheIssueColumns) {
  const std::string text = millpbm::dem::testing::tiny_lab_mill_text(MILLPBM_SOURCE_DIR, 0.03, 0.02);
  const fs::path dir = unique_dir("millpbm_dem_cli_test");
  fs::create_directories(dir);
  const std::string mill = (dir / "tiny.toml").string();
  std::ofstream(mill) << text;
  const fs::path out = dir / "tiny_out";
  fs::remove_all(out);
  Result r = run("dem " + mill + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("summary:"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "spectra.h5"));
  for (const auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  const std::string mat = std::string(MILLPBM_SOURCE_DIR) + "/datasets/materials/lab_mill_illustrative.toml";
  r = run("rates " + (out / "spectra.h5").string() + " " + mat + " --out " + out.string() + " --form B --energy onset");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = read_file((out / "dem_rates.csv").string());
  EXPECT_EQ(
      csv.substr(0, csv.find('\n')),
      "class,upper_um,lower_um,representative_um,particles,collision_freq_per_s,above_threshold_freq_per_s,rate_per_s");
  EXPECT_NE(csv.find("\n1,"), std::string::npos);
  EXPECT_NE(csv.find("\n2,"), std::string::npos);
  // A bad material key after a good spectra file: exit 2, dem_rates.csv untouched.
  const std::string bad = (dir / "bad_material2.toml").string();
  std::ofstream(bad) << "f_mat_kg_per_J_m = 1.0\nx_wmin = 2\n";
  const fs::path out2 = dir / "rates_never2";
  fs::remove_all(out2);
  r = run("rates " + (out / "spectra.h5").string() + " " + bad + " --out " + out2.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("x_w_min_J_m_per_kg"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out2));
}

}  // namespace

// Outputs that survive faults (issue 8): `millpbm dem` stages its set beside DIR and moves it in
// at the end, and checkpoints beside DIR during the run.
namespace {

// The tiny mill of the end-to-end test with extra [run] lines.
std::string tiny_mill(const std::string& name, double record_s, const std::string& run_lines) {
  const std::string text = millpbm::dem::testing::tiny_lab_mill_text(MILLPBM_SOURCE_DIR, 0.03, record_s, "", run_lines);
  const fs::path dir = unique_dir("millpbm_dem_cli_faults");
  fs::create_directories(dir);
  const std::string mill = (dir / (name + ".toml")).string();
  std::ofstream(mill) << text;
  return mill;
}

// Every file and folder under `dir` with its bytes ("" for folders), by relative path.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    out[rel] = e.is_directory() ? std::string() : read_file(e.path().string());
  }
  return out;
}

std::vector<std::string> partial_folders(const fs::path& parent) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(parent))
    if (e.path().filename().string().find(".partial-") != std::string::npos) out.push_back(e.path().string());
  return out;
}

// Starts `millpbm dem MILL --out OUT --quiet`, waits until `wait_for` exists, sends SIGINT and
// returns the exit status (128 + signal for a clean interruption), or -1 if the run ended first.
int interrupt_when_exists(const std::string& mill, const fs::path& out, const fs::path& wait_for) {
  const pid_t pid = fork();
  if (pid == 0) {
    signal(SIGINT, SIG_DFL);  // a shell may start the test with SIGINT ignored
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execl(MILLPBM_EXE, MILLPBM_EXE, "dem", mill.c_str(), "--out", out.c_str(), "--quiet", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(wait_for)) {
    if (waitpid(pid, &status, WNOHANG) == pid) return -1;  // ended before the checkpoint appeared
    if (std::chrono::steady_clock::now() > give_up) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(pid, SIGINT);
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(DemFaults, InterruptLeavesDirAsItWasTheSideCheckpointResumesAndARerunLeavesNoEarlierFile) {
  const fs::path dir = unique_dir("millpbm_dem_cli_faults");
  fs::remove_all(dir);
  const fs::path out = dir / "out", side = dir / "out.checkpoint.bin";
  // An earlier run's set, with VTK frames that the next run does not write, and a file of the user's.
  const std::string earlier = tiny_mill("earlier", 0.02, "vtk_interval_s = 0.01");
  Result r = run("dem " + earlier + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::is_directory(out / "vtk"));
  ASSERT_FALSE(fs::exists(side)) << "a finished run removes its side checkpoint";
  std::ofstream(out / "notes.txt") << "the user's own file\n";
  const auto before = snapshot(out);

  // (a) Ctrl-C after the first periodic checkpoint: DIR byte-identical, no staging folder left.
  const std::string mill = tiny_mill("long", 0.3, "checkpoint_interval_s = 0.02");
  EXPECT_EQ(interrupt_when_exists(mill, out, side), 130);
  EXPECT_EQ(snapshot(out), before);
  EXPECT_TRUE(partial_folders(dir).empty());
  ASSERT_TRUE(fs::exists(side)) << "the periodic checkpoint must survive the interruption";

  // (b) Resume from the side checkpoint and finish: the same end state as an uninterrupted run.
  r = run("dem " + mill + " --out " + out.string() + " --restart " + side.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(side));
  const fs::path straight = dir / "straight";
  r = run("dem " + mill + " --out " + straight.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_file((out / "checkpoint_final.bin").string()), read_file((straight / "checkpoint_final.bin").string()))
      << "the resumed run must end bit-identical to the uninterrupted one";

  // (c) The rerun replaced the earlier set: no VTK frames of the earlier run, new spectra; the
  // user's file stays.
  EXPECT_FALSE(fs::exists(out / "vtk"));
  EXPECT_NE(read_file((out / "spectra.h5").string()), before.at("spectra.h5"));
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{".millpbm-dem.files", "checkpoint_final.bin", "notes.txt", "spectra.h5"}));
  EXPECT_TRUE(partial_folders(dir).empty());
}

// A failing run (here: a restart file that does not fit the mill) leaves DIR untouched too.
TEST(DemFaults, RefusedRestartLeavesDirAsItWas) {
  const fs::path dir = unique_dir("millpbm_dem_cli_faults_refused");
  fs::remove_all(dir);
  const fs::path out = dir / "out";
  const std::string mill = tiny_mill("refused", 0.01, "");
  Result r = run("dem " + mill + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto before = snapshot(out);
  const std::string bogus = (dir / "bogus.bin").string();
  std::ofstream(bogus) << "not a checkpoint";
  r = run("dem " + mill + " --out " + out.string() + " --restart " + bogus);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("not a millpbm DEM checkpoint"), std::string::npos) << r.output;
  EXPECT_EQ(snapshot(out), before);
  EXPECT_TRUE(partial_folders(dir).empty());
}


// --engine liggghts (issue 12): a mill-file key LIGGGHTS cannot honour, and options of the other
// engine, are refused before anything runs or is written (no LIGGGHTS needed for that).
TEST(DemCli, LiggghtsEngineRefusesWhatItCannotHonour) {
  const std::string mill = mutated("exact_cylinder", "facets = 64", "facets = 0");
  const fs::path out = unique_dir("millpbm_dem_cli_test") / "out_never";
  fs::remove_all(out);
  Result r = run("dem " + mill + " --out " + out.string() + " --engine liggghts");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(mill), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'drum.facets'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  r = run("dem " + kLabMill + " --out " + out.string() + " --engine liggghts --threads 2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  r = run("dem " + kLabMill + " --out " + out.string() + " --ranks 2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--ranks"), std::string::npos) << r.output;
  r = run("dem " + kLabMill + " --out " + out.string() + " --mpi-launcher srun");  // MPI is LIGGGHTS'
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--mpi-launcher"), std::string::npos) << r.output;
  r = run("dem " + kLabMill + " --out " + out.string() + " --engine liggghts --ranks 2 --mpi-launcher mpiexec");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run("dem " + kLabMill + " --out " + out.string() + " --engine lammps");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
