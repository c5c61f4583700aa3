#include "src/common/output_set.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <utility>
#include <vector>
#include <stdexcept>

#include "src/common/input_error.h"
#include "src/common/output_names.h"

namespace fs = std::filesystem;

namespace millpbm {
namespace {

// Paths to remove when the process is interrupted, kept in fixed storage that a signal handler may
// read: a slot is filled, then marked used; the handler only reads used slots.
constexpr int kSlots = 32;
char g_paths[kSlots][PATH_MAX];
volatile sig_atomic_t g_used[kSlots];
volatile sig_atomic_t g_committing = 0;  // a signal now is deferred until the commit is done
volatile sig_atomic_t g_deferred = 0;

void register_path(const fs::path& p) {
  const std::string& s = p.native();
  if (s.size() >= PATH_MAX) return;
  for (int i = 0; i < kSlots; ++i)
    if (!g_used[i]) {
      std::memcpy(g_paths[i], s.c_str(), s.size() + 1);
      g_used[i] = 1;
      return;
    }
}

void unregister_path(const fs::path& p) {
  for (int i = 0; i < kSlots; ++i)
    if (g_used[i] && p.native() == g_paths[i]) g_used[i] = 0;
}

bool same_name(const char* a, const char* b) {
  for (; *a && *a == *b; ++a, ++b) {
  }
  return *a == *b;
}

// Removes `name` under `dirfd` and everything below it, with async-signal-safe calls only.
void remove_tree(int dirfd, const char* name) {
  if (::unlinkat(dirfd, name, 0) == 0) return;  // a file (or a link)
  const int fd = ::openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  struct Entry {  // struct linux_dirent64
    std::uint64_t ino;
    std::int64_t off;
    unsigned short reclen;
    unsigned char type;
    char name[1];
  };
  alignas(8) char buffer[4096];
  for (bool removed_any = true; removed_any;) {
    // Entries are removed while the folder is read, so read it again from the start until a
    // pass removes nothing.
    removed_any = false;
    ::lseek(fd, 0, SEEK_SET);
    for (long n; (n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer)) > 0;)
      for (long offset = 0; offset < n;) {
        const auto* e = reinterpret_cast<const Entry*>(buffer + offset);
        offset += e->reclen;
        if (same_name(e->name, ".") || same_name(e->name, "..")) continue;
        remove_tree(fd, e->name);
        removed_any = true;
      }
  }
  ::close(fd);
  ::unlinkat(dirfd, name, AT_REMOVEDIR);
}

void say(const char* text) {
  std::size_t n = 0;
  while (text[n]) ++n;
  [[maybe_unused]] const ssize_t ignored = ::write(2, text, n);
}

[[noreturn]] void end_interrupted(int sig) {
  say(sig == SIGINT ? "\nmillpbm: interrupted (SIGINT)" : "\nmillpbm: interrupted (SIGTERM)");
  say(": the output folder is left as it was before this run, or complete\n");
  ::_exit(128 + sig);
}

void on_interrupt(int sig) {
  if (g_committing) {
    g_deferred = sig;
    return;
  }
  for (int i = 0; i < kSlots; ++i)
    if (g_used[i]) remove_tree(AT_FDCWD, g_paths[i]);
  end_interrupted(sig);
}

// Marks a commit: a signal that arrives meanwhile waits for its end, then ends the process.
class CommitGuard {
 public:
  CommitGuard() { g_committing = 1; }
  ~CommitGuard() {
    g_committing = 0;
    if (g_deferred) end_interrupted(g_deferred);
  }
};

std::string manifest_name(const std::string& command) { return ".millpbm-" + command + ".files"; }

std::set<std::string> read_manifest(const fs::path& file) {
  std::set<std::string> names;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.find('/') == std::string::npos && line != "." && line != "..") names.insert(line);
  return names;
}

// The manifests of the other commands in `dir`: command -> its listed names.
std::vector<std::pair<std::string, std::set<std::string>>> other_manifests(const fs::path& dir, const std::string& command) {
  std::vector<std::pair<std::string, std::set<std::string>>> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  const std::string prefix = ".millpbm-", suffix = ".files";
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string other = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (other != command) out.emplace_back(other, read_manifest(entry.path()));
  }
  return out;
}

// Refuses when one of `names`, present in `dir`, is listed by another command's manifest.
void refuse_foreign(const fs::path& dir, const std::string& command, const std::set<std::string>& names) {
  std::error_code ec;
  for (const auto& [other, listed] : other_manifests(dir, command))
    for (const std::string& n : names)
      if (listed.count(n) && fs::exists(dir / n, ec))
        throw InputError((dir / n).string() + ": written by `millpbm " + other + "` (listed in " +
                         (dir / manifest_name(other)).string() + "); `millpbm " + command +
                         "` writes a file of that name: choose another --out folder, or pass --force to replace it");
}

std::set<std::string> registered_names(const std::string& command) {
  std::set<std::string> names;
  for (const CommandFiles& c : command_files())
    if (c.command == command)
      for (std::string_view f : c.files) names.emplace(f);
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
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

void check_foreign_files(const fs::path& dir, const std::string& command) {
  refuse_foreign(normalised(dir), command, registered_names(command));
}

OutputSet::OutputSet(const fs::path& dir, std::string command, bool force)
    : dir_(normalised(dir)), command_(std::move(command)), force_(force) {
  std::error_code ec;
  if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec))
    throw InputError(dir.string() + ": exists and is not a folder; --out needs a folder");
  if (!force_) refuse_foreign(dir_, command_, registered_names(command_));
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
  const CommitGuard guard;  // an interrupt now waits until the set is in place
  const std::string manifest = manifest_name(command_);
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(staging_)) names.insert(entry.path().filename().string());
  if (!force_) refuse_foreign(dir_, command_, names);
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
    // --force: the files taken over leave the other commands' lists.
    for (const auto& [other, listed] : other_manifests(dir_, command_)) {
      std::set<std::string> kept;
      for (const std::string& n : listed)
        if (!names.count(n)) kept.insert(n);
      if (kept.size() == listed.size()) continue;
      std::ofstream out(dir_ / manifest_name(other), std::ios::trunc);
      for (const std::string& n : kept) out << n << '\n';
    }
  }
  committed_ = true;
  unregister_path(staging_);
}

void write_file_atomically(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  // Built with append(): GCC 12 warns falsely (-Wrestrict) on "." + std::string.
  std::string name(".");
  name.append(target.filename().string()).append(".tmp-").append(std::to_string(::getpid()));
  const fs::path tmp = target.parent_path() / name;
  register_path(tmp);
  try {
    write(tmp);
    const CommitGuard guard;
    fs::rename(tmp, target);
    unregister_path(tmp);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    unregister_path(tmp);
    throw;
  }
}

}  // namespace millpbm
