#include "src/common/output_set.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "src/common/input_error.h"

namespace fs = std::filesystem;

namespace millpbm {
namespace {

// Staging folders and temporary files to remove when the process is interrupted. The mutex also
// keeps an interrupt from acting in the middle of a commit.
struct Pending {
  std::mutex mutex;
  std::vector<fs::path> paths;
};

Pending& pending() {
  static Pending* p = new Pending;  // never destroyed: the signal thread may use it at exit
  return *p;
}

void register_path(const fs::path& p) {
  std::lock_guard lock(pending().mutex);
  pending().paths.push_back(p);
}

void unregister_path(const fs::path& p) {
  std::lock_guard lock(pending().mutex);
  auto& v = pending().paths;
  v.erase(std::remove(v.begin(), v.end(), p), v.end());
}

sigset_t interrupt_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

void wait_for_interrupt() {
  const sigset_t set = interrupt_signals();
  int sig = 0;
  if (sigwait(&set, &sig) != 0) return;
  std::lock_guard lock(pending().mutex);
  for (const fs::path& p : pending().paths) {
    std::error_code ignored;
    fs::remove_all(p, ignored);
  }
  const char* name = sig == SIGINT ? "SIGINT" : "SIGTERM";
  std::fprintf(stderr, "\nmillpbm: interrupted (%s): the output folder is left as it was before this run\n", name);
  std::fflush(stderr);
  ::_exit(128 + sig);
}

std::string manifest_name(const std::string& command) { return ".millpbm-" + command + ".files"; }

std::set<std::string> read_manifest(const fs::path& file) {
  std::set<std::string> names;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.find('/') == std::string::npos && line != "." && line != "..") names.insert(line);
  return names;
}

// The folder `dir` holds nothing but `command`'s previous set (or nothing at all).
bool holds_only_previous_set(const fs::path& dir, const std::string& command) {
  const std::string manifest = manifest_name(command);
  const std::set<std::string> previous = read_manifest(dir / manifest);
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name != manifest && !previous.count(name)) return false;
  }
  return true;
}

bool is_current_dir_or_above(const fs::path& dir) {
  std::error_code ec;
  fs::path cwd = fs::current_path(ec);
  if (ec) return false;
  for (; !cwd.empty(); cwd = cwd.parent_path()) {
    if (fs::equivalent(cwd, dir, ec)) return true;
    if (cwd == cwd.root_path()) break;
  }
  return false;
}

fs::path normalised(const fs::path& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

}  // namespace

void install_interrupt_cleanup() {
  static std::once_flag once;
  std::call_once(once, [] {
    const sigset_t set = interrupt_signals();
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread(wait_for_interrupt).detach();
  });
}

void unblock_interrupts_in_child() {
  const sigset_t set = interrupt_signals();
  pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
}

OutputSet::OutputSet(fs::path dir, std::string command) : dir_(normalised(dir)), command_(std::move(command)) {
  std::error_code ec;
  if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec))
    throw InputError(dir.string() + ": exists and is not a folder; --out needs a folder");
  const fs::path parent = dir_.parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw InputError(dir.string() + ": cannot create the folder above it (" + ec.message() + ")");
  std::string name(".");
  name.append(dir_.filename().string()).append(".partial-").append(std::to_string(::getpid()));
  staging_ = parent / name;
  fs::remove_all(staging_, ec);
  register_path(staging_);
  if (!fs::create_directory(staging_, ec) || ec) {
    unregister_path(staging_);
    throw InputError(dir.string() + ": cannot create the output folder beside it (" +
                     (ec ? ec.message() : std::string("already exists")) + ")");
  }
}

OutputSet::~OutputSet() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
  unregister_path(staging_);
}

void OutputSet::commit() {
  std::lock_guard lock(pending().mutex);  // an interrupt now waits until the set is in place
  const std::string manifest = manifest_name(command_);
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(staging_)) names.insert(entry.path().filename().string());
  {
    std::ofstream out(staging_ / manifest, std::ios::trunc);
    for (const std::string& n : names) out << n << '\n';
    if (!out) throw std::runtime_error("cannot write " + (staging_ / manifest).string());
  }
  std::error_code ec;
  if (!fs::exists(dir_, ec)) {
    fs::rename(staging_, dir_);
  } else if (holds_only_previous_set(dir_, command_) && !is_current_dir_or_above(dir_) &&
             ::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) == 0) {
    fs::remove_all(staging_, ec);  // the previous set, now at the staging path
  } else {
    // Shared folder: file by file, then drop what the previous set had and this one lacks.
    const std::set<std::string> previous = read_manifest(dir_ / manifest);
    for (const std::string& n : names) {
      const fs::path target = dir_ / n;
      if (fs::is_directory(target, ec)) fs::remove_all(target, ec);
      fs::rename(staging_ / n, target);
    }
    for (const std::string& n : previous)
      if (!names.count(n)) fs::remove_all(dir_ / n, ec);
    fs::rename(staging_ / manifest, dir_ / manifest);
    fs::remove_all(staging_, ec);
  }
  committed_ = true;
  auto& v = pending().paths;
  v.erase(std::remove(v.begin(), v.end(), staging_), v.end());
}

void write_file_atomically(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  // Built with append(): GCC 12 warns falsely (-Wrestrict) on "." + std::string.
  std::string name(".");
  name.append(target.filename().string()).append(".tmp-").append(std::to_string(::getpid()));
  const fs::path tmp = target.parent_path() / name;
  register_path(tmp);
  try {
    write(tmp);
    std::lock_guard lock(pending().mutex);
    fs::rename(tmp, target);
    auto& v = pending().paths;
    v.erase(std::remove(v.begin(), v.end(), tmp), v.end());
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    unregister_path(tmp);
    throw;
  }
}

}  // namespace millpbm
