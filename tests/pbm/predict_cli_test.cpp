// End-to-end tests of `millpbm predict`: the case file of issue 2 as written, the tabulated case,
// and bad input (exit code 2, a one-line message naming the file and the key, no output written).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "tests/pbm/austin_case.h"

namespace fs = std::filesystem;

namespace {

const std::string kAustinCase = millpbm::test::kAustinCaseToml;

const std::string kTableCase = R"([grid]
upper_um = [4000, 2000, 1000]
[selection]
model = "table"
rate_per_min = [0.5, 0.3, 0.0]
[breakage]
model = "table"
b = [[0, 0, 0], [0.6, 0, 0], [0.4, 1, 0]]
[feed]
mass_fraction = [1.0]
[output]
times_min = [0, 1, 2, 5]
)";

struct RunResult {
  int exit_code;
  std::string output;
};

class PredictCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("millpbm_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write_case(const std::string& text, const std::string& name = "case.toml") {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  RunResult run(const std::string& args) {
    const std::string cmd = std::string(MILLPBM_EXECUTABLE) + " " + args + " 2>&1";
    FILE* pipe = popen(cmd.c_str(), "r");
    std::string out;
    char buf[4096];
    while (size_t got = fread(buf, 1, sizeof buf, pipe)) out.append(buf, got);
    const int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
  }
  // Runs predict on a modified Austin case and expects a clean refusal mentioning `key`.
  void expect_refused(const std::string& text, const std::string& key, const std::string& extra = "") {
    const fs::path c = write_case(text);
    const fs::path out = dir_ / "out";
    const RunResult r = run("predict " + c.string() + " --out " + out.string() + " " + extra);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.string()), std::string::npos) << "message names the file: " << r.output;
    EXPECT_NE(r.output.find(key), std::string::npos) << "message names '" << key << "': " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
    EXPECT_FALSE(fs::exists(out)) << "nothing written";
  }
  static std::string replace(std::string text, const std::string& from, const std::string& to) {
    const auto pos = text.find(from);
    if (pos == std::string::npos) throw std::logic_error("test bug: '" + from + "' not in case");
    return text.replace(pos, from.size(), to);
  }
  fs::path dir_;
};

std::vector<std::vector<double>> read_psd(const fs::path& csv, std::string* header) {
  std::ifstream in(csv);
  std::getline(in, *header);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST_F(PredictCli, IssueCaseFileRunsAsWrittenAndWritesPsdCsvWithExactColumns) {
  const fs::path c = write_case(kAustinCase);
  const RunResult r = run("predict " + c.string() + " --out " + (dir_ / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string header;
  const auto rows = read_psd(dir_ / "out" / "psd.csv", &header);
  // Issue 19: the lab units of the case file (minutes, µm), the top edge printed as typed.
  EXPECT_EQ(header, "time_min,class,upper_um,lower_um,mass_fraction");
  ASSERT_EQ(rows.size(), 4u * 20u);
  EXPECT_EQ(rows[0][1], 1.0);             // class counts from 1 at the coarsest
  EXPECT_EQ(rows[0][2], 4000.0);          // upper_um of class 1: top_um = 4000, exactly
  EXPECT_EQ(rows[19][3], 0.0);            // the pan's lower_um
  EXPECT_NEAR(rows[0][4], 0.7, 1e-15);
  EXPECT_EQ(rows[79][0], 10.0);           // 10 min, as the case says
  double mass = 0.0;
  for (std::size_t i = 60; i < 80; ++i) mass += rows[i][4];
  EXPECT_NEAR(mass, 1.0, 1e-12);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "psd.h5"));
}

// Issue 11, item 3: x10, x50, x80 beside psd.csv, log-linear between class edges.
TEST_F(PredictCli, SizeStatisticsAreWrittenBesidePsdCsv) {
  const fs::path c = write_case(kAustinCase);
  ASSERT_EQ(run("predict " + c.string() + " --out " + (dir_ / "out").string()).exit_code, 0);
  std::string header;
  const auto rows = read_psd(dir_ / "out" / "psd_stats.csv", &header);
  EXPECT_EQ(header, "time_min,x10_um,x50_um,x80_um");
  ASSERT_EQ(rows.size(), 4u);
  // The feed: 70 % in 4–2.83 mm, 30 % in 2.83–2 mm; passing 0.3 at 2.83 mm and 0 at 2 mm.
  const double x1 = 4000.0, x2 = 4000.0 / std::sqrt(2.0), x3 = 2000.0;  // µm
  EXPECT_NEAR(rows[0][1], x3 * std::pow(x2 / x3, 0.1 / 0.3), 1e-9);
  EXPECT_NEAR(rows[0][2], x2 * std::pow(x1 / x2, 0.2 / 0.7), 1e-9);
  EXPECT_NEAR(rows[0][3], x2 * std::pow(x1 / x2, 0.5 / 0.7), 1e-9);
  for (std::size_t t = 1; t < rows.size(); ++t) {
    EXPECT_LT(rows[t][3], rows[t - 1][3]) << "grinding makes x80 fall";
    EXPECT_LT(rows[t][1], rows[t][2]);
    EXPECT_LT(rows[t][2], rows[t][3]);
  }
}

TEST_F(PredictCli, TabulatedCaseReproducesReidOracleWithEverySolver) {
  const fs::path c = write_case(kTableCase);
  std::vector<std::string> solvers = {"cvode", "reid"};
  if (MILLPBM_TEST_PETSC) solvers.push_back("petsc");
  for (const std::string& solver : solvers) {
    const RunResult r = run("predict " + c.string() + " --out " + (dir_ / solver).string() + " --solver " + solver);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    std::string header;
    const auto rows = read_psd(dir_ / solver / "psd.csv", &header);
    ASSERT_EQ(rows.size(), 12u);
    EXPECT_NEAR(rows[9][4], 0.082085, 1e-6) << solver;
    EXPECT_NEAR(rows[10][4], 0.211568, 1e-6) << solver;
    EXPECT_NEAR(rows[11][4], 0.706347, 1e-6) << solver;
  }
}

TEST_F(PredictCli, EveryCommandHasHelp) {
  const RunResult top = run("--help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.output.find("predict"), std::string::npos);
  const RunResult sub = run("predict --help");
  EXPECT_EQ(sub.exit_code, 0);
  EXPECT_NE(sub.output.find("--solver"), std::string::npos);
}

TEST_F(PredictCli, RunsAreDeterministic) {
  const fs::path c = write_case(kAustinCase);
  ASSERT_EQ(run("predict " + c.string() + " --out " + (dir_ / "a").string()).exit_code, 0);
  ASSERT_EQ(run("predict " + c.string() + " --out " + (dir_ / "b").string()).exit_code, 0);
  std::ifstream a(dir_ / "a" / "psd.csv"), b(dir_ / "b" / "psd.csv");
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  EXPECT_EQ(sa.str(), sb.str());
}

TEST_F(PredictCli, MissingKeyIsRefused) { expect_refused(replace(kAustinCase, "classes = 20", ""), "grid.classes"); }
TEST_F(PredictCli, WrongTypeIsRefused) { expect_refused(replace(kAustinCase, "alpha = 1.2", "alpha = \"1.2\""), "selection.alpha"); }
TEST_F(PredictCli, NegativeSizeIsRefused) {
  expect_refused(replace(kTableCase, "upper_um = [4000, 2000, 1000]", "upper_um = [4000, -2000, 1000]"), "grid.upper_um");
}
TEST_F(PredictCli, NonMonotoneSizesAreRefused) {
  expect_refused(replace(kTableCase, "upper_um = [4000, 2000, 1000]", "upper_um = [4000, 1000, 2000]"), "grid.upper_um");
}
TEST_F(PredictCli, FeedNotSummingToOneIsRefusedUnlessNormalised) {
  const std::string text = replace(kAustinCase, "[0.7, 0.3]", "[0.7, 0.2]");
  expect_refused(text, "feed.mass_fraction");
  const fs::path c = write_case(text);
  const RunResult r = run("predict " + c.string() + " --out " + (dir_ / "n").string() + " --normalize-feed");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::string header;
  const auto rows = read_psd(dir_ / "n" / "psd.csv", &header);
  EXPECT_NEAR(rows[0][4], 0.7 / 0.9, 1e-15);
}
TEST_F(PredictCli, BreakageColumnNotSummingToOneIsRefused) {
  expect_refused(replace(kTableCase, "[0.4, 1, 0]]", "[0.3, 1, 0]]"), "breakage.b");
}
TEST_F(PredictCli, NanAndInfinityAreRefused) {
  expect_refused(replace(kAustinCase, "alpha = 1.2", "alpha = nan"), "selection.alpha");
  expect_refused(replace(kAustinCase, "a_per_min = 0.8", "a_per_min = inf"), "selection.a_per_min");
  expect_refused(replace(kAustinCase, "[0.7, 0.3]", "[0.7, nan]"), "feed.mass_fraction");
}
TEST_F(PredictCli, UnknownModelNameIsRefused) {
  expect_refused(replace(kAustinCase, "model = \"austin\"", "model = \"austen\""), "selection.model");
}
TEST_F(PredictCli, MisspeltKeyIsRefused) { expect_refused(replace(kAustinCase, "lambda = 3.0", "lamda = 3.0"), "unknown key 'lamda' in [selection]; did you mean 'lambda'?"); }
TEST_F(PredictCli, SizesInTheWrongUnitAreRefusedOrWarnedAbout) {
  expect_refused(replace(kAustinCase, "top_um = 4000", "top_um = 0.004"), "for 0.004 m write 4000");
  const fs::path c = write_case(replace(kAustinCase, "top_um = 4000", "top_um = 200000"));
  const RunResult r = run("predict " + c.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("millpbm: warning: " + c.string() + ":2: key 'grid.top_um': the top size is 200000 um, more than 100 mm"),
            std::string::npos)
      << r.output;
}
TEST_F(PredictCli, OutputTimesNotIncreasingAreRefused) {
  expect_refused(replace(kAustinCase, "[0.0, 0.5, 2.0, 10.0]", "[0.0, 2.0, 0.5]"), "output.times_min");
}
TEST_F(PredictCli, NonMonotoneAustinBreakageIsRefused) {
  // Φ = 1.6 on this √2 grid (γ 0.85, β 4.5) makes b_{j+1,j} < 0 (from Φ ≈ 1.48 on).
  expect_refused(replace(kAustinCase, "phi = 0.55", "phi = 1.6"), "breakage");
}
// Issue 11, item 5: δ > 0 drives Φ_j above 1 in the fine classes while every b_ij stays >= 0.
TEST_F(PredictCli, AustinBreakageWithPhiJAboveOneButMonotoneRunsWithAWarning) {
  const fs::path c = write_case(replace(replace(kAustinCase, "phi = 0.55", "phi = 0.9"), "delta = 0.0", "delta = 0.05"));
  const RunResult r = run("predict " + c.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: " + c.string() + ": [breakage] Phi_j"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("B is monotone"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "psd.csv"));
}
TEST_F(PredictCli, ADirectoryGivenAsAFileIsNamedAsSuch) {
  fs::create_directories(dir_ / "folder.toml");
  RunResult r = run("predict " + (dir_ / "folder.toml").string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("folder.toml: is a directory; expected a case TOML file"), std::string::npos) << r.output;
  const fs::path c = write_case(kAustinCase);
  r = run("predict " + c.string() + " --params " + dir_.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a directory; expected a params.csv file"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}
TEST_F(PredictCli, AnUnknownSubcommandSuggestsTheNearest) {
  RunResult r = run("fti data.csv --out x");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown command 'fti'; did you mean fit?"), std::string::npos) << r.output;
  r = run("predcit case.toml --out x");
  EXPECT_NE(r.output.find("did you mean predict?"), std::string::npos) << r.output;
  r = run("zzzzzz");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output.find("did you mean"), std::string::npos) << r.output;
}
TEST_F(PredictCli, UnreadableCaseFileIsRefused) {
  const RunResult r = run("predict " + (dir_ / "missing.toml").string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing.toml"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}
TEST_F(PredictCli, UnwritableOutputFolderIsRefused) {
  const fs::path c = write_case(kAustinCase);
  std::ofstream(dir_ / "a_file") << "x";
  const RunResult r = run("predict " + c.string() + " --out " + (dir_ / "a_file" / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("a_file"), std::string::npos);
}
TEST_F(PredictCli, ReidRefusesNonLinearKinetics) {
  const fs::path c = write_case(kAustinCase + "[kinetics]\nmodel = \"cushioning\"\nc = 1.0\nreference_um = 500\n");
  const RunResult r = run("predict " + c.string() + " --out " + (dir_ / "out").string() + " --solver reid");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  EXPECT_EQ(run("predict " + c.string() + " --out " + (dir_ / "out").string()).exit_code, 0);
}

TEST_F(PredictCli, ParamsFileOfAFitReplacesCaseParameters) {
  const fs::path c = write_case(kAustinCase);
  std::ofstream(dir_ / "params.csv") << "name,value,std_error,ci95_low,ci95_high,unit\n"
                                     << "a_per_min,1.6,0.01,1.58,1.62,1/min\nlambda,0,0,0,0,1\n";
  // The same case with the values written into the file must give the identical result.
  std::string edited = replace(replace(kAustinCase, "a_per_min = 0.8", "a_per_min = 1.6"), "lambda = 3.0", "lambda = 0");
  const fs::path c2 = write_case(edited, "edited.toml");
  ASSERT_EQ(run("predict " + c.string() + " --params " + (dir_ / "params.csv").string() + " --out " + (dir_ / "p").string()).exit_code, 0);
  ASSERT_EQ(run("predict " + c2.string() + " --out " + (dir_ / "e").string()).exit_code, 0);
  std::string h1, h2;
  const auto a = read_psd(dir_ / "p" / "psd.csv", &h1);
  const auto b = read_psd(dir_ / "e" / "psd.csv", &h2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i][4], b[i][4]);
  std::ofstream(dir_ / "bad.csv") << "name,value\nalpha,abc\n";
  const RunResult r = run("predict " + c.string() + " --params " + (dir_ / "bad.csv").string() + " --out " + (dir_ / "x").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("bad.csv:2"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

TEST_F(PredictCli, FineModelGridIsAggregatedOntoSieveGrid) {
  std::string text = replace(kAustinCase, "ratio = 1.4142135623730951", "classes_per_octave = 4");
  text = replace(text, "classes = 20", "classes = 40");
  text = replace(text, "times_min = [0.0, 0.5, 2.0, 10.0]",
                 "times_min = [0.0, 0.5, 2.0, 10.0]\nsieve_upper_um = [4000, 2000, 1000, 500, 250, 125, 62.5, 31.25, 15.625, 7.8125]");
  const fs::path c = write_case(text);
  const RunResult r = run("predict " + c.string() + " --out " + (dir_ / "s").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string h1, h2;
  const auto fine = read_psd(dir_ / "s" / "psd.csv", &h1);
  const auto sieve = read_psd(dir_ / "s" / "psd_sieve.csv", &h2);
  EXPECT_EQ(h2, "time_min,class,upper_um,lower_um,mass_fraction");
  ASSERT_EQ(sieve.size(), 4u * 10u);
  // sieve class 2 = fine classes 5..8 (4 per octave); the sieve pan collects fine classes 37..40
  for (std::size_t t = 0; t < 4; ++t) {
    EXPECT_NEAR(sieve[t * 10 + 1][4], fine[t * 40 + 4][4] + fine[t * 40 + 5][4] + fine[t * 40 + 6][4] + fine[t * 40 + 7][4], 1e-15);
    EXPECT_NEAR(sieve[t * 10 + 9][4], fine[t * 40 + 36][4] + fine[t * 40 + 37][4] + fine[t * 40 + 38][4] + fine[t * 40 + 39][4], 1e-15);
  }
  expect_refused(replace(text, "62.5,", "60,"), "output.sieve_upper_um");
}
