#include "app/study/slurm_runner.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "src/common/input_error.h"
#include "src/common/output_set.h"

namespace millpbm::study {
namespace fs = std::filesystem;
namespace {

constexpr const char* kStatusFile = ".millpbm-slurm.status";
constexpr const char* kJobsFile = ".millpbm-slurm.jobs";
constexpr const char* kScriptFile = "study.sbatch";

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text_atomically(const fs::path& target, const std::string& text) {
  write_file_atomically(target, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  });
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// A word for bash, single-quoted unless it is plainly safe.
std::string shell_quote(const std::string& word) {
  const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return (std::isalnum(static_cast<unsigned char>(c)) != 0) || std::strchr("/._-+=:,%@", c) != nullptr;
  });
  if (plain) return word;
  std::string q = "'";
  for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string shell_array(const std::vector<std::string>& argv) {
  std::string s = "(";
  for (std::size_t i = 0; i < argv.size(); ++i) {
    if (i > 0) s += ' ';
    s += shell_quote(argv[i]);
  }
  return s + ")";
}

struct Captured {
  int code = -1;  // exit code; 128 + signal; -1 when it could not start; 124 on the timeout
  std::string output;
};

// Runs `argv` (argv[0] looked up on PATH), stdout and stderr together, for at most `timeout_s`.
Captured capture(const std::vector<std::string>& argv, double timeout_s) {
  Captured c;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    c.output = std::string("cannot create a pipe: ") + std::strerror(errno);
    return c;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));  // NOLINT: POSIX signature
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    c.output = fmt::format("cannot start {}: {}", argv[0], std::strerror(rc));
    return c;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool timed_out = false;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (n < 0 && errno != EINTR) break;
    if (n <= 0) continue;
    char chunk[4096];
    const ssize_t got = ::read(fds[0], chunk, sizeof chunk);
    if (got > 0) {
      c.output.append(chunk, static_cast<std::size_t>(got));
    } else if (got == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) break;
  if (timed_out)
    c.code = 124;
  else if (WIFEXITED(status))
    c.code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status))
    c.code = 128 + WTERMSIG(status);
  return c;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

// The tasks of array job `job` still known to squeue, by array index: their state (PENDING,
// RUNNING, COMPLETING, ...). nullopt when squeue failed for another reason than a job it no longer
// knows (then the caller keeps its last view).
std::optional<std::map<int, std::string>> queue_states(const std::string& job, std::string* error) {
  const Captured c = capture({"squeue", "--noheader", "--array", "--jobs", job, "--format", "%K %T"}, 60.0);
  std::map<int, std::string> states;
  if (c.code != 0) {
    if (c.output.find("Invalid job id") != std::string::npos) return states;  // purged: none left
    if (error) *error = trimmed(c.output);
    return std::nullopt;
  }
  for (const std::string& line : lines_of(c.output)) {
    std::istringstream in(line);
    std::string index, state;
    if (!(in >> index >> state)) continue;
    char* end = nullptr;
    const long k = std::strtol(index.c_str(), &end, 10);
    // A task in a final state (squeue may list one briefly) has left the queue as far as we care.
    static const std::set<std::string> kFinal = {"COMPLETED", "CANCELLED", "FAILED", "TIMEOUT", "NODE_FAIL",
                                                 "PREEMPTED", "BOOT_FAIL", "DEADLINE", "OUT_OF_MEMORY", "REVOKED"};
    if (end != index.c_str() && *end == '\0' && kFinal.count(state) == 0) states[static_cast<int>(k)] = state;
  }
  return states;
}

bool is_running(const std::string& state) {
  return state == "RUNNING" || state == "COMPLETING" || state == "SIGNALING" || state == "STAGE_OUT";
}

struct Status {
  std::string kind;  // "", "running", "done", "failed"
  std::string where;  // running: "<job>_<k> <host>"
  int code = 0;       // failed
  std::string step, log;
};

Status read_status(const fs::path& folder) {
  Status s;
  const std::vector<std::string> lines = lines_of(read_text(folder / kStatusFile));
  if (lines.empty()) return s;
  std::istringstream first(lines[0]);
  first >> s.kind;
  if (s.kind == "failed") {
    first >> s.code;
    if (lines.size() > 1) s.step = lines[1];
    if (lines.size() > 2) s.log = lines[2];
  } else {
    std::getline(first >> std::ws, s.where);
  }
  return s;
}

// The line of a task's log that says what went wrong: the last one naming an error, else the last.
std::string telling_line(const fs::path& log) {
  std::string last, last_error;
  for (const std::string& line : lines_of(read_text(log))) {
    if (trimmed(line).empty()) continue;
    if (line.rfind("millpbm study: variant ", 0) == 0) continue;  // the script's own failure line
    last = line;
    if (line.find("error") != std::string::npos) last_error = line;
  }
  return trimmed(last_error.empty() ? last : last_error);
}

fs::path task_log(const fs::path& folder, const std::string& job, int k) {
  return folder / fmt::format("slurm-{}_{}.log", job, k);
}

struct JobRecord {
  std::string job;
  std::vector<int> variants;
};

std::vector<JobRecord> read_jobs(const fs::path& out) {
  std::vector<JobRecord> jobs;
  for (const std::string& line : lines_of(read_text(out / kJobsFile))) {
    std::istringstream in(line);
    JobRecord r;
    std::string list;
    if (!(in >> r.job >> list)) continue;
    std::istringstream items(list);
    for (std::string item; std::getline(items, item, ',');)
      if (!item.empty()) r.variants.push_back(std::atoi(item.c_str()));
    jobs.push_back(std::move(r));
  }
  return jobs;
}

void write_jobs(const fs::path& out, const std::vector<JobRecord>& jobs) {
  std::string text;
  for (const JobRecord& r : jobs) {
    std::string list;
    for (int k : r.variants) {
      if (!list.empty()) list += ',';
      list += std::to_string(k);
    }
    text += r.job + " " + list + "\n";
  }
  write_text_atomically(out / kJobsFile, text);
}

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_wait_signal(int sig) { g_signal = sig; }

// SIGINT and SIGTERM set g_signal while this lives (the wait turns them into scancel); the
// previous handlers (the output sets' cleanup) come back afterwards.
class WaitSignals {
 public:
  WaitSignals() {
    g_signal = 0;
    struct sigaction action {};
    action.sa_handler = on_wait_signal;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGINT, &action, &old_int_);
    ::sigaction(SIGTERM, &action, &old_term_);
  }
  ~WaitSignals() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  WaitSignals(const WaitSignals&) = delete;
  WaitSignals& operator=(const WaitSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// Sleeps `seconds`, waking early on a signal.
void nap(double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (g_signal == 0 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
}

// Ctrl-C (or SIGTERM) while submitting or waiting: scancel the arrays, say how to resume, exit.
[[noreturn]] void cancel_and_exit(const std::set<std::string>& jobs, const fs::path& out,
                                  const std::function<void(const std::string&)>& say) {
  const int sig = g_signal;
  for (const std::string& job : jobs) {
    const Captured c = capture({"scancel", job}, 60.0);
    say(fmt::format("millpbm study: interrupted: scancel {}{}", job, c.code == 0 ? "" : " failed: " + trimmed(c.output)));
  }
  say(fmt::format("millpbm study: {} is resumable: rerun the same command to resubmit the variants that did not finish "
                  "(finished ones are not rerun)",
                  out.string()));
  std::exit(128 + sig);
}

struct Waited {
  const VariantRun* run = nullptr;
  std::string job;
};

}  // namespace

std::string array_spec(const std::vector<int>& indices, int max_parallel) {
  std::vector<int> k(indices);
  std::sort(k.begin(), k.end());
  k.erase(std::unique(k.begin(), k.end()), k.end());
  std::string spec;
  for (std::size_t i = 0; i < k.size();) {
    std::size_t j = i;
    while (j + 1 < k.size() && k[j + 1] == k[j] + 1) ++j;
    if (!spec.empty()) spec += ',';
    spec += j == i ? std::to_string(k[i]) : fmt::format("{}-{}", k[i], k[j]);
    i = j + 1;
  }
  if (max_parallel > 0) spec += "%" + std::to_string(max_parallel);
  return spec;
}

std::string sbatch_script(const std::vector<VariantRun>& variants, const std::vector<int>& array, const fs::path& out,
                          const SlurmOptions& options, const std::string& source) {
  std::string s;
  s += "#!/bin/bash\n";
  s += fmt::format("# millpbm study {}: {} variant{}, one job array task per variant (the array index is the\n",
                   source, variants.size(), variants.size() == 1 ? "" : "s");
  s += "# variant's number k). Written by `millpbm study --scheduler slurm` and kept: `sbatch THIS_FILE`\n";
  s += "# resubmits the variants of --array below, `sbatch --array=2,5 THIS_FILE` others. Task k runs in\n";
  s += "# DIR/variant_<k>/, exactly as `millpbm study --jobs N` does locally: millpbm dem on its mill.toml\n";
  s += "# (continuing from its checkpoint when one exists), millpbm rates, then the done stamp\n";
  s += "# .millpbm-study.done. It writes its state to .millpbm-slurm.status and its log to\n";
  s += "# slurm-<job>_<k>.log there. `millpbm study STUDY --out DIR --collect` gathers the finished ones.\n";
  s += "#SBATCH --job-name=" + shell_quote("millpbm-" + options.study_name) + "\n";
  s += "#SBATCH --array=" + array_spec(array, options.max_parallel) + "\n";
  s += "#SBATCH --output=" + shell_quote((out / "variant_%a" / "slurm-%A_%a.log").string()) + "\n";
  s += fmt::format("#SBATCH --ntasks={}\n", std::max(1, options.ntasks));
  s += fmt::format("#SBATCH --cpus-per-task={}\n", std::max(1, options.cpus_per_task));
  if (!options.partition.empty()) s += "#SBATCH --partition=" + shell_quote(options.partition) + "\n";
  if (!options.time.empty()) s += "#SBATCH --time=" + shell_quote(options.time) + "\n";
  for (const std::string& a : options.sbatch_args) s += "#SBATCH " + a + "\n";
  s += "set -uo pipefail\n";
  s += "k=${SLURM_ARRAY_TASK_ID:?this script runs as a Slurm array task: submit it with sbatch}\n";
  s += "case $k in\n";
  for (const VariantRun& v : variants) {
    s += fmt::format("  {})\n", v.index);
    s += "    v=" + shell_quote(v.folder.string()) + "\n";
    s += "    dem=" + shell_array(v.dem_argv) + "\n";
    s += "    checkpoint=" + (v.checkpoint.empty() ? std::string("''") : shell_quote(v.checkpoint.string())) + "\n";
    s += "    rates=" + shell_array(v.rates_argv) + "\n";
    s += "    stamp=" + shell_quote(trimmed(v.stamp_text)) + "\n";
    s += "    ;;\n";
  }
  s += fmt::format("  *) echo \"millpbm study: no variant $k in this study (1 to {})\" >&2; exit 2 ;;\n", variants.size());
  s += "esac\n";
  s += "log=\"$v/slurm-${SLURM_ARRAY_JOB_ID}_$k.log\"\n";
  s += "status() { printf '%s\\n' \"$@\" > \"$v/.millpbm-slurm.status.tmp\" && mv -f \"$v/.millpbm-slurm.status.tmp\" "
       "\"$v/.millpbm-slurm.status\"; }\n";
  s += "fail() { status \"failed $1\" \"$2\" \"$log\"; echo \"millpbm study: variant $k: $2 exited with code $1\" >&2; "
       "exit \"$1\"; }\n";
  s += "trap 'fail 143 \"the task (SIGTERM: scancel, time limit or preemption)\"' TERM\n";
  s += "rm -f \"$v/.millpbm-study.done\"\n";
  s += "status \"running ${SLURM_ARRAY_JOB_ID}_$k $(hostname)\"\n";
  s += "restart=()\n";
  s += "if [[ -n $checkpoint && -f $checkpoint ]]; then restart=(--restart \"$checkpoint\"); fi\n";
  s += "echo \"millpbm study: variant $k: ${dem[*]} ${restart[*]}; then ${rates[*]}\"\n";
  s += "\"${dem[@]}\" \"${restart[@]}\" || fail $? \"millpbm dem\"\n";
  s += "\"${rates[@]}\" || fail $? \"millpbm rates\"\n";
  s += "{ printf '%s\\n' \"$stamp\" > \"$v/.millpbm-study.done.tmp\" && mv -f \"$v/.millpbm-study.done.tmp\" "
       "\"$v/.millpbm-study.done\"; } || fail 1 \"writing the done stamp\"\n";
  s += "status \"done ${SLURM_ARRAY_JOB_ID}_$k\"\n";
  return s;
}

std::string slurm_variant_state(const fs::path& out, const VariantRun& variant) {
  const Status st = read_status(variant.folder);
  if (st.kind == "failed")
    return fmt::format("failed: {} exited with code {}; log {}", st.step, st.code, st.log);
  for (const JobRecord& r : read_jobs(out)) {
    if (std::find(r.variants.begin(), r.variants.end(), variant.index) == r.variants.end()) continue;
    std::string error;
    const auto states = queue_states(r.job, &error);
    if (!states) return fmt::format("unknown (squeue: {})", error);
    const auto it = states->find(variant.index);
    if (it == states->end()) continue;
    if (is_running(it->second))
      return fmt::format("running in job {}_{}{}", r.job, variant.index, st.kind == "running" ? " (" + st.where + ")" : "");
    return fmt::format("{} in job {}_{}", it->second == "PENDING" ? "pending" : it->second, r.job, variant.index);
  }
  if (st.kind == "running") return "ended without finishing (" + st.where + "; cancelled, time limit or node failure?)";
  return "not run yet (no task of it in the queue)";
}

SlurmOutcome run_on_slurm(const std::vector<VariantRun>& variants, const std::vector<bool>& done, const fs::path& out,
                          const SlurmOptions& options, const std::string& source,
                          const std::function<void(const std::string&)>& say) {
  SlurmOutcome outcome;
  const std::size_t n = variants.size();
  // From here on SIGINT/SIGTERM cancel what was submitted (also during sbatch: once it has
  // answered, its array is recorded and cancelled) instead of ending the process at once.
  const WaitSignals signals;
  // Tasks an earlier submission still has in the queue are waited for, not resubmitted.
  std::vector<Waited> waited;
  std::vector<JobRecord> kept;
  std::set<int> queued;
  for (const JobRecord& r : read_jobs(out)) {
    std::string error;
    const auto states = queue_states(r.job, &error);
    if (g_signal) cancel_and_exit({}, out, say);  // nothing submitted by this call yet
    if (!states) throw std::runtime_error(fmt::format("squeue for job {} failed: {}", r.job, error));
    JobRecord still{r.job, {}};
    for (int k : r.variants) {
      if (k < 1 || static_cast<std::size_t>(k) > n || done[static_cast<std::size_t>(k - 1)] || queued.count(k)) continue;
      if (states->count(k) == 0) continue;
      still.variants.push_back(k);
      queued.insert(k);
      waited.push_back({&variants[static_cast<std::size_t>(k - 1)], r.job});
    }
    if (!still.variants.empty()) kept.push_back(still);
  }
  std::vector<int> submit;
  for (std::size_t i = 0; i < n; ++i)
    if (!done[i] && queued.count(variants[i].index) == 0) submit.push_back(variants[i].index);
  if (!queued.empty())
    say(fmt::format("millpbm study: {} variant{} still queued by an earlier submission (variants {}), waited for, "
                    "not resubmitted", queued.size(), queued.size() == 1 ? "" : "s",
                    array_spec({queued.begin(), queued.end()}, 0)));

  if (!submit.empty()) {
    for (int k : submit) fs::remove(variants[static_cast<std::size_t>(k - 1)].folder / kStatusFile);
    const fs::path script = out / kScriptFile;
    write_text_atomically(script, sbatch_script(variants, submit, out, options, source));
    fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
    const Captured c = capture({"sbatch", "--parsable", script.string()}, 120.0);
    if (c.code != 0 && g_signal) cancel_and_exit({}, out, say);  // sbatch was interrupted: nothing submitted
    if (c.code != 0)
      throw std::runtime_error(fmt::format("sbatch {} failed (exit code {}): {}", script.string(), c.code,
                                           c.code == -1 ? c.output + " (is Slurm installed? see docs/cluster.md)"
                                                        : trimmed(c.output)));
    // --parsable prints "<job id>[;<cluster>]"; warnings, if any, come on lines before it.
    const std::vector<std::string> lines = lines_of(trimmed(c.output));
    std::string job = lines.empty() ? "" : lines.back();
    job = job.substr(0, job.find(';'));
    if (job.empty() || !std::all_of(job.begin(), job.end(), [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)) != 0; }))
      throw std::runtime_error(fmt::format("sbatch {}: expected a job id, got '{}'", script.string(), trimmed(c.output)));
    outcome.job_id = job;
    kept.push_back({job, submit});
    for (int k : submit) waited.push_back({&variants[static_cast<std::size_t>(k - 1)], job});
    say(fmt::format("millpbm study: submitted job array {} ({} task{}: variants {}) with {}; task logs "
                    "{}/variant_<k>/slurm-{}_<k>.log",
                    job, submit.size(), submit.size() == 1 ? "" : "s", array_spec(submit, options.max_parallel),
                    script.string(), out.string(), job));
  }
  write_jobs(out, kept);
  if (g_signal) {
    std::set<std::string> submitted;
    if (!outcome.job_id.empty()) submitted.insert(outcome.job_id);
    cancel_and_exit(submitted, out, say);
  }
  if (!options.wait) {
    say(fmt::format("millpbm study: --no-wait: not waiting; `millpbm study {} --out {} --collect` gathers the "
                    "finished variants into study.csv, a rerun resubmits the missing or failed ones",
                    source, out.string()));
    return outcome;
  }
  outcome.waited = true;

  // The wait: squeue first, then the files (a task leaves the queue only after writing them).
  std::set<std::string> jobs;
  for (const Waited& w : waited) jobs.insert(w.job);
  std::map<std::string, std::map<int, std::string>> view;  // the last good squeue answer per job
  std::vector<bool> finished(waited.size(), false);
  std::string last_line;
  int failed_refused = 0, failed_other = 0;
  const std::size_t done_before = static_cast<std::size_t>(std::count(done.begin(), done.end(), true));
  for (;;) {
    for (const std::string& job : jobs) {
      if (g_signal) break;
      std::string error;
      if (auto states = queue_states(job, &error))
        view[job] = std::move(*states);
      else
        say("millpbm study: squeue failed (" + error + "); trying again");
    }
    if (g_signal) cancel_and_exit(jobs, out, say);
    std::size_t n_done = done_before, running = 0, pending = 0, failed = 0;
    for (std::size_t i = 0; i < waited.size(); ++i) {
      const Waited& w = waited[i];
      const auto& states = view[w.job];
      const auto it = states.find(w.run->index);
      const Status st = read_status(w.run->folder);
      if (run_done(w.run->folder, w.run->mill_toml)) {
        ++n_done;
        finished[i] = true;
        continue;
      }
      const bool in_queue = it != states.end();
      std::string failure;
      int code = 0;
      if (st.kind == "failed" && !in_queue) {  // (a requeued task is in the queue again)
        code = st.code;
        const fs::path log = st.log.empty() ? task_log(w.run->folder, w.job, w.run->index) : fs::path(st.log);
        const std::string why = telling_line(log);
        failure = fmt::format("{}: {} exited with code {} (log {}){}", w.run->label, st.step, st.code, log.string(),
                              why.empty() ? "" : ": " + why);
      } else if (!in_queue) {
        const fs::path log = task_log(w.run->folder, w.job, w.run->index);
        failure = fmt::format("{}: task {}_{} left the queue without finishing (cancelled, time limit or node "
                              "failure; log {})",
                              w.run->label, w.job, w.run->index, log.string());
        code = 1;
      } else if (is_running(it->second)) {
        ++running;
        continue;
      } else {
        ++pending;
        continue;
      }
      ++failed;
      if (!finished[i]) {
        finished[i] = true;
        outcome.failures.push_back(failure);
        (code == 2 ? failed_refused : failed_other) += 1;
        say("millpbm study: " + failure);
      }
    }
    const std::string line = fmt::format("millpbm study: {} of {} done, {} running, {} pending{}", n_done, n, running,
                                         pending, failed ? fmt::format(", {} failed", failed) : std::string());
    if (line != last_line) say(line);
    last_line = line;
    if (running == 0 && pending == 0) break;
    nap(options.poll_s);
  }
  outcome.all_refused_input = failed_other == 0 && failed_refused > 0;
  return outcome;
}

}  // namespace millpbm::study
