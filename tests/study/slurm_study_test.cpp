// `millpbm study --scheduler slurm` against a real one-node Slurm (issue 21): started by
// tests/study/slurm_study_test.sh with scripts/local-slurm.sh, which passes SLURM_CONF and stops
// the daemons afterwards, also on failure. Without SLURM_CONF every test here fails (it must not
// pass silently where Slurm could not start).
//
//  - a three-variant study of a tiny mill: study.csv byte-identical to the local runner's (--jobs 1),
//    one array of three tasks, the readable script, a log per task;
//  - Ctrl-C while waiting: scancel on the array, exit 130, DIR resumable: the rerun resubmits only
//    the variants that did not finish and study.csv is again the local one;
//  - --no-wait, a task cancelled while pending, --collect gathering the finished ones and naming
//    the missing one, then a rerun resubmitting only that one;
//  - a variant whose mill file the DEM refuses: its error in its task log and in the message, exit
//    2, the other variants complete.
// Each tiny DEM run takes well under a second (the Ctrl-C study: about one); every wait here has a
// timeout, and the script runs the binary under `timeout`.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream is(path, std::ios::binary);
  std::ostringstream s;
  s << is.rdbuf();
  return s.str();
}

// The tiny mill of tests/study/study_command_test.cpp: 24 balls, ~75 feed particles in two classes.
const char* const kTinyMill = R"(# tiny mill for the Slurm study tests
[drum]
diameter_m = 0.04
length_m = 0.02
speed_fraction_critical = 0.7
facets = 0
[materials.steel]
density_kg_m3 = 7800
youngs_modulus_Pa = 1.0e8
poisson_ratio = 0.3
[materials.glass]
density_kg_m3 = 2500
youngs_modulus_Pa = 1.0e8
poisson_ratio = 0.3
[[interactions]]
pair = ["steel", "steel"]
restitution = 0.8
friction = 0.4
[[interactions]]
pair = ["steel", "glass"]
restitution = 0.6
friction = 0.5
[[interactions]]
pair = ["glass", "glass"]
restitution = 0.6
friction = 0.5
[balls]
material = "steel"
diameter_m = 0.005
count = 24
[feed]
material = "glass"
diameter_m = [0.002, 0.0014]
mass_fraction = [0.5, 0.5]
mass_kg = 0.0004
[run]
settle_s = 0.02
record_s = 0.05
dt_s = "auto"
seed = 3
progress_interval_s = 0
)";

const char* const kMaterial = "f_mat_kg_per_J_m = 1.0\nx_w_min_J_m_per_kg = 1.0e-5\n";
// Three variants: ball size and count zipped.
const char* const kThreeBallSizes =
    "[vary]\n\"balls.diameter_m\" = [0.005, 0.004, 0.0045]\n\"balls.count\" = [24, 46, 33]\n";

struct Result {
  int code = -1;
  std::string output;
};

bool wait_until(const std::function<bool()>& ready, double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return ready();
}

class SlurmStudy : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* conf = std::getenv("SLURM_CONF");
    ASSERT_TRUE(conf != nullptr && fs::is_regular_file(conf))
        << "SLURM_CONF is not set to a slurm.conf: run this test through tests/study/slurm_study_test.sh (ctest "
           "-R slurm_study), which starts a one-node Slurm with scripts/local-slurm.sh";
    dir_ = fs::temp_directory_path() /
           ("millpbm_slurm_study_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "tiny.toml") << kTinyMill;
    std::ofstream(dir_ / "glass.toml") << kMaterial;
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  void write_study(const std::string& body) {
    std::ofstream(dir_ / "study.toml") << "mill = \"tiny.toml\"\nmaterial = \"glass.toml\"\n" << body;
  }
  std::string study_args(const fs::path& out, const std::string& extra) const {
    return "study '" + (dir_ / "study.toml").string() + "' --out '" + out.string() + "' " + extra;
  }
  // Runs a shell command line with stdout and stderr together, under `timeout`.
  Result shell(const std::string& command, int timeout_s = 120) {
    const fs::path log = dir_ / "log.txt";
    const std::string cmd =
        "timeout " + std::to_string(timeout_s) + " " + command + " > '" + log.string() + "' 2>&1 < /dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(log)};
  }
  Result millpbm(const std::string& args, int timeout_s = 120) {
    return shell(std::string("'") + MILLPBM_EXECUTABLE + "' " + args, timeout_s);
  }
  Result local(const fs::path& out) { return millpbm(study_args(out, "--jobs 1")); }
  Result slurm(const fs::path& out, const std::string& extra = "") {
    return millpbm(study_args(out, "--scheduler slurm --poll 0.3 " + extra));
  }
  // The array job id that `millpbm study` printed ("submitted job array 12 (...").
  static std::string job_id(const std::string& output) {
    std::smatch m;
    const std::regex re(R"(submitted job array (\d+) )");
    return std::regex_search(output, m, re) ? m[1].str() : std::string();
  }
  // Whether squeue still lists any task of `job`.
  bool in_queue(const std::string& job) {
    const Result r = shell("squeue --noheader --array --jobs " + job + " --format %i", 30);
    return r.code == 0 && r.output.find(job) != std::string::npos;
  }
  fs::path out(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

TEST_F(SlurmStudy, AThreeVariantStudyOnSlurmWritesTheLocalRunnersStudyCsvByteForByte) {
  write_study(kThreeBallSizes);
  const Result l = local(out("local"));
  ASSERT_EQ(l.code, 0) << l.output;
  const Result s = slurm(out("slurm"), "--max-parallel 2 --sbatch-arg=--mem=200M");
  ASSERT_EQ(s.code, 0) << s.output;
  const std::string job = job_id(s.output);
  ASSERT_FALSE(job.empty()) << s.output;
  EXPECT_NE(s.output.find("(3 tasks: variants 1-3%2)"), std::string::npos) << s.output;
  EXPECT_NE(s.output.find("millpbm study: 3 of 3 done, 0 running, 0 pending"), std::string::npos) << s.output;
  const std::string csv = read_text(out("local") / "study.csv");
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(read_text(out("slurm") / "study.csv"), csv);
  // One readable script: one array, the options, the variants' exact commands.
  const std::string script = read_text(out("slurm") / "study.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=1-3%2\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --mem=200M\n"), std::string::npos) << script;
  EXPECT_NE(script.find(" dem " + (out("slurm") / "variant_2" / "mill.toml").string()), std::string::npos) << script;
  EXPECT_NE(script.find(" rates " + (out("slurm") / "variant_2" / "spectra.h5").string()), std::string::npos);
  for (int k = 1; k <= 3; ++k) {
    const fs::path v = out("slurm") / ("variant_" + std::to_string(k));
    const std::string log = read_text(v / ("slurm-" + job + "_" + std::to_string(k) + ".log"));
    EXPECT_NE(log.find("millpbm dem: "), std::string::npos) << log;
    EXPECT_NE(log.find("dem_rates.csv"), std::string::npos) << log;
    EXPECT_EQ(read_text(v / ".millpbm-slurm.status"), "done " + job + "_" + std::to_string(k) + "\n");
    // Each task ran millpbm rates too, as the local runner does: the same dem_rates.csv.
    EXPECT_EQ(read_text(v / "dem_rates.csv"), read_text(out("local") / ("variant_" + std::to_string(k)) / "dem_rates.csv"));
  }
  // A rerun finds everything done: nothing submitted, the same study.csv.
  const Result again = slurm(out("slurm"));
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(again.output.find("submitted"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("variant 3 of 3: done earlier with this mill.toml, not rerun"), std::string::npos);
  EXPECT_EQ(read_text(out("slurm") / "study.csv"), csv);
}

TEST_F(SlurmStudy, CtrlCWhileWaitingCancelsTheArrayAndARerunResubmitsOnlyTheUnfinishedVariants) {
  // ~1 s per variant, one at a time: variant 1 finishes, then Ctrl-C while the next runs or waits.
  write_study(std::string("[set]\n\"run.record_s\" = 1.0\n") + kThreeBallSizes);
  const fs::path slurm_out = out("slurm");
  const fs::path log = dir_ / "interrupted.txt";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::setpgid(0, 0);  // its own process group, as a terminal's foreground job
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    const std::string study = (dir_ / "study.toml").string(), o = slurm_out.string();
    ::execl(MILLPBM_EXECUTABLE, MILLPBM_EXECUTABLE, "study", study.c_str(), "--out", o.c_str(), "--scheduler", "slurm",
            "--max-parallel", "1", "--poll", "0.3", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  const bool first_done = wait_until([&] { return fs::exists(slurm_out / "variant_1" / ".millpbm-study.done"); }, 90);
  ::kill(-pid, SIGINT);  // Ctrl-C: the whole foreground group
  int status = 0;
  const bool ended = wait_until([&] { return ::waitpid(pid, &status, WNOHANG) == pid; }, 60);
  if (!ended) {
    ::kill(-pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  const std::string output = read_text(log);
  ASSERT_TRUE(first_done) << output;
  ASSERT_TRUE(ended) << output;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << output;
  const std::string job = job_id(output);
  ASSERT_FALSE(job.empty()) << output;
  EXPECT_NE(output.find("interrupted: scancel " + job), std::string::npos) << output;
  EXPECT_TRUE(wait_until([&] { return !in_queue(job); }, 60)) << "array " << job << " still queued after scancel";
  EXPECT_FALSE(fs::exists(slurm_out / "variant_3" / ".millpbm-study.done")) << output;
  const auto first_mtime = fs::last_write_time(slurm_out / "variant_1" / "spectra.h5");

  // The rerun: variant 1 is not rerun; the others are resubmitted as one new array.
  const Result rerun = slurm(slurm_out);
  ASSERT_EQ(rerun.code, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("variant 1 of 3: done earlier with this mill.toml, not rerun"), std::string::npos)
      << rerun.output;
  EXPECT_NE(rerun.output.find("(2 tasks: variants 2-3)"), std::string::npos) << rerun.output;
  EXPECT_EQ(fs::last_write_time(slurm_out / "variant_1" / "spectra.h5"), first_mtime);
  const Result l = local(out("local"));
  ASSERT_EQ(l.code, 0) << l.output;
  EXPECT_EQ(read_text(slurm_out / "study.csv"), read_text(out("local") / "study.csv"));
}

TEST_F(SlurmStudy, NoWaitThenACancelledTaskThenCollectGathersTheFinishedAndARerunOnlyTheMissing) {
  write_study(kThreeBallSizes);
  const fs::path slurm_out = out("slurm");
  // Held: nothing starts before variant 3's task is cancelled.
  const Result submitted = slurm(slurm_out, "--no-wait --sbatch-arg=--hold");
  ASSERT_EQ(submitted.code, 0) << submitted.output;
  EXPECT_NE(submitted.output.find("--no-wait: not waiting"), std::string::npos) << submitted.output;
  const std::string job = job_id(submitted.output);
  ASSERT_FALSE(job.empty()) << submitted.output;
  EXPECT_FALSE(fs::exists(slurm_out / "study.csv"));
  ASSERT_EQ(shell("scancel " + job + "_3").code, 0);
  ASSERT_EQ(shell("scontrol release " + job).code, 0);
  ASSERT_TRUE(wait_until([&] { return !in_queue(job); }, 90)) << "array " << job << " did not finish";

  const Result collected = millpbm(study_args(slurm_out, "--collect"));
  ASSERT_EQ(collected.code, 0) << collected.output;
  EXPECT_NE(collected.output.find("variant 3 of 3: not finished: "), std::string::npos) << collected.output;
  EXPECT_NE(collected.output.find("collected 2 of 3 variants"), std::string::npos) << collected.output;
  const std::string partial = read_text(slurm_out / "study.csv");
  EXPECT_NE(partial.find("\n2,"), std::string::npos) << partial;
  EXPECT_EQ(partial.find("\n3,"), std::string::npos) << partial;

  const Result rerun = slurm(slurm_out);
  ASSERT_EQ(rerun.code, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("(1 task: variants 3)"), std::string::npos) << rerun.output;
  const Result l = local(out("local"));
  ASSERT_EQ(l.code, 0) << l.output;
  EXPECT_EQ(read_text(slurm_out / "study.csv"), read_text(out("local") / "study.csv"));
}

TEST_F(SlurmStudy, AVariantWhoseMillFileTheDemRefusesFailsWithItsLogTheOthersComplete) {
  // A time step far above the stable one: the mill reader accepts it, `millpbm dem` refuses it.
  write_study("[vary]\n\"run.seed\" = [3, 4, 5]\n\"run.dt_s\" = [\"auto\", \"auto\", 1.0]\n");
  const fs::path slurm_out = out("slurm");
  const Result r = slurm(slurm_out);
  EXPECT_EQ(r.code, 2) << r.output;
  const std::string job = job_id(r.output);
  ASSERT_FALSE(job.empty()) << r.output;
  const fs::path task_log = slurm_out / "variant_3" / ("slurm-" + job + "_3.log");
  EXPECT_NE(r.output.find("variant 3 of 3: millpbm dem exited with code 2 (log " + task_log.string() + "): "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("key 'run.dt_s'"), std::string::npos) << r.output;
  EXPECT_NE(read_text(task_log).find("key 'run.dt_s': dt 1 s is above the stable dt"), std::string::npos)
      << read_text(task_log);
  for (int k = 1; k <= 2; ++k)
    EXPECT_TRUE(fs::exists(slurm_out / ("variant_" + std::to_string(k)) / ".millpbm-study.done")) << r.output;
  EXPECT_FALSE(fs::exists(slurm_out / "study.csv"));  // a failed study writes no study.csv
  // --collect then gathers the two, naming the failure.
  const Result c = millpbm(study_args(slurm_out, "--collect"));
  ASSERT_EQ(c.code, 0) << c.output;
  EXPECT_NE(c.output.find("variant 3 of 3: not finished: failed: millpbm dem exited with code 2; log " +
                          task_log.string()),
            std::string::npos)
      << c.output;
}

}  // namespace
