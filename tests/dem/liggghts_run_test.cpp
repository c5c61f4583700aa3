// A short lab-mill run of `millpbm dem --engine liggghts` on 1 and 2 MPI ranks (slow suite). Needs
// the Debian `liggghts` on PATH; without it the program prints why and exits with 77, which ctest
// reports as skipped (SKIP_RETURN_CODE in tests/dem/CMakeLists.txt).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "dem/liggghts_run.h"
#include "src/spectra/spectra.h"
#include "tests/dem/cli_run.h"

namespace {

namespace fs = std::filesystem;

using Result = millpbm::test::CliResult;

Result run(const std::string& args) { return millpbm::test::run_millpbm(args); }

// The lab mill with a short schedule: 0.05 s of settling, 0.01 s recorded.
fs::path short_lab_mill(const fs::path& dir) {
  std::ifstream in(std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml");
  std::string text{std::istreambuf_iterator<char>(in), {}};
  text.replace(text.find("settle_s = 0.5"), 14, "settle_s = 0.05");
  text.replace(text.find("record_s = 1.0"), 14, "record_s = 0.01");
  fs::create_directories(dir);
  const fs::path p = dir / "lab_mill_short.toml";
  std::ofstream(p) << text;
  return p;
}

// The LIGGGHTS engine's drum power against the built-in engine's on the short schedule, relative:
// measured 0.479 W with 1 rank and 0.442 W with 2 against the built-in 0.443 W (+8 % and -0.2 %;
// two built-in seeds differ by 0.5 %), the spin-up of a charge inserted at rest depending on where
// insertion put it (LIGGGHTS places the smallest particles first). At steady state, over 1 s, the
// two agree within 0.5 % (bench/RESULTS.md, issue 12). 20 % leaves room for other realisations and
// still fails on a wrong sign, component or unit.
constexpr double kPowerTolerance = 0.2;

class LiggghtsRun : public ::testing::TestWithParam<int> {};

TEST_P(LiggghtsRun, ShortLabMillGivesTheBuiltinLayoutWithEngineLiggghts) {
  const int ranks = GetParam();
  const fs::path dir = fs::temp_directory_path() / ("millpbm_liggghts_run_" + std::to_string(::getpid()) + "_" +
                                                    std::to_string(ranks));
  const fs::path mill = short_lab_mill(dir);
  const fs::path out = dir / "dem";
  const Result r = run("dem " + mill.string() + " --out " + out.string() + " --engine liggghts --ranks " +
                       std::to_string(ranks));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("liggghts: MILLPBM stage record"), std::string::npos) << r.output;  // progress streamed
  const millpbm::dem::Spectra s = millpbm::dem::read_spectra_h5((out / "spectra.h5").string());
  EXPECT_EQ(s.engine, "liggghts");
  EXPECT_EQ(s.particles, 1125);
  EXPECT_EQ(s.feed_particles, 500);
  EXPECT_EQ(s.balls, 625);
  EXPECT_NE(r.output.find("summary: 1125 particles (500 feed)"), std::string::npos) << r.output;
  // 0.01 s less one frame interval of 2 steps.
  EXPECT_NEAR(s.window_s, 0.01, 2 * 1.5e-6 + 1e-12);
  ASSERT_EQ(s.classes.size(), 1u);
  EXPECT_EQ(s.classes[0].particles, 500);
  // Impacts with balls, walls and other feed particles (shortly after insertion the feed is still
  // spread over the drum: ~150 impacts per feed particle per second on the lab mill, so ~750 here).
  for (int t = 0; t < 3; ++t) EXPECT_GT(s.classes[0].impacts[t], 0) << millpbm::dem::partner_name(t);
  EXPECT_GT(s.classes[0].collision_freq_per_s(s.window_s), 20.0);
  for (double w : s.classes[0].contact_work_J_per_kg) ASSERT_GE(w, 0.0);
  // The drum power from the mesh torque (fix mesh/surface/stress): measured, so neither 0 nor NaN,
  // and the dissipation, which LIGGGHTS does not give, NaN rather than a 0 that reads as measured.
  ASSERT_TRUE(std::isfinite(s.drum_work_J)) << s.power_method;
  EXPECT_NE(s.power_method.find("mesh/surface/stress"), std::string::npos) << s.power_method;
  EXPECT_TRUE(std::isnan(s.dissipated_J));
  EXPECT_GT(s.power_W(), 0.0);
  EXPECT_TRUE(fs::exists(out / "liggghts" / "drum_torque.txt"));
  // Against the built-in engine on the same schedule (the charge is being spun up from rest here:
  // 0.44 W for built-in seeds 1 and 2 against 0.96 W at steady state).
  const fs::path builtin = dir / "builtin";
  const Result b = run("dem " + mill.string() + " --out " + builtin.string() + " --threads 1 --quiet");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  const double builtin_W = millpbm::dem::read_spectra_h5((builtin / "spectra.h5").string()).power_W();
  std::printf("drum power, short schedule: liggghts (%d rank%s) %.4g W, builtin %.4g W\n", ranks, ranks > 1 ? "s" : "",
              s.power_W(), builtin_W);
  EXPECT_NEAR(s.power_W() / builtin_W, 1.0, kPowerTolerance) << s.power_W() << " W against " << builtin_W << " W";
  // The input and the log stay, the trajectory FIFO does not (the disk use is bounded).
  EXPECT_TRUE(fs::exists(out / "liggghts" / "in.liggghts"));
  EXPECT_TRUE(fs::exists(out / "liggghts" / "drum.stl"));
  EXPECT_TRUE(fs::exists(out / "liggghts" / "log.liggghts"));
  EXPECT_FALSE(fs::exists(out / "liggghts" / "traj.bin"));
  // The rates read it unchanged.
  const Result rates = run("rates " + (out / "spectra.h5").string() + " " + MILLPBM_SOURCE_DIR +
                           "/datasets/materials/lab_mill_illustrative.toml --out " + out.string());
  EXPECT_EQ(rates.exit_code, 0) << rates.output;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Ranks, LiggghtsRun, ::testing::Values(1, 2));

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (millpbm::dem::find_on_path("liggghts").empty()) {
    std::printf("SKIPPED: no `liggghts` on PATH; %s\n", millpbm::dem::kLiggghtsInstallHint);
    return 77;
  }
  return RUN_ALL_TESTS();
}
