#include "app/study/child_runs.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstring>
#include <stdexcept>

#include "src/common/input_error.h"


namespace millpbm::study {
namespace {

struct Running {
  const ChildRun* run = nullptr;
  std::size_t step = 0;  // 0: run->argv, k: run->then[k - 1]
  pid_t pid = -1;
  int out_fd = -1, err_fd = -1;
  std::string out_buffer, err_buffer, last_err_line;
};

// Forwards the complete lines in `buffer` and keeps the unfinished rest.
void forward_lines(std::string& buffer, const std::string& label, const std::function<void(const std::string&)>& print,
                   std::string* last_line) {
  std::size_t start = 0;
  for (std::size_t nl = buffer.find('\n'); nl != std::string::npos; nl = buffer.find('\n', start)) {
    const std::string line = buffer.substr(start, nl - start);
    if (!line.empty()) {
      print(label + ": " + line);
      if (last_line) *last_line = line;
    }
    start = nl + 1;
  }
  buffer.erase(0, start);
}

// Reads what is there on `fd`; closes it (-1) at end of file.
void drain(int& fd, std::string& buffer) {
  char chunk[4096];
  const ssize_t n = ::read(fd, chunk, sizeof chunk);
  if (n > 0) {
    buffer.append(chunk, static_cast<std::size_t>(n));
  } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
    ::close(fd);
    fd = -1;
  }
}

const std::vector<std::string>& step_argv(const ChildRun& run, std::size_t step) {
  return step == 0 ? run.argv : run.then[step - 1];
}

// How a failure names the command: a run's first command is its `millpbm dem`; a later one
// (`millpbm rates SPECTRA ...`) by its subcommand.
std::string step_name(const ChildRun& run, std::size_t step) {
  if (step == 0) return "millpbm dem";
  const std::vector<std::string>& argv = run.then[step - 1];
  return argv.size() > 1 ? "millpbm " + argv[1] : argv[0];
}

Running spawn(const ChildRun& run, std::size_t step = 0) {
  const std::vector<std::string>& args = step_argv(run, step);
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0)
    throw std::runtime_error(run.label + ": cannot create a pipe: " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  std::vector<char*> argv;
  argv.reserve(run.argv.size() + 1);
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));  // NOLINT: POSIX signature
  argv.push_back(nullptr);
  Running r;
  r.run = &run;
  r.step = step;
  const int rc = ::posix_spawn(&r.pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (rc != 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    throw std::runtime_error(run.label + ": cannot start " + args[0] + ": " + std::strerror(rc));
  }
  // Only the parent's ends are non-blocking (the child's stdout must block when the pipe is full):
  // the loop reads whatever each pipe holds after poll() without waiting on any one child.
  for (int fd : {out_pipe[0], err_pipe[0]}) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  r.out_fd = out_pipe[0];
  r.err_fd = err_pipe[0];
  return r;
}

// Waits for the child; its exit code, or 128 + the signal that ended it.
int reap(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 1;
}

}  // namespace

void run_children(const std::vector<ChildRun>& runs, int jobs, const std::function<void(const std::string&)>& print) {
  if (jobs < 1) jobs = 1;
  std::vector<Running> running;
  std::size_t next = 0;
  std::string failure;
  int failure_code = 0;
  while ((next < runs.size() && failure.empty()) || !running.empty()) {
    while (failure.empty() && next < runs.size() && running.size() < static_cast<std::size_t>(jobs))
      running.push_back(spawn(runs[next++]));
    std::vector<pollfd> fds;
    for (const Running& r : running) {
      if (r.out_fd >= 0) fds.push_back({r.out_fd, POLLIN, 0});
      if (r.err_fd >= 0) fds.push_back({r.err_fd, POLLIN, 0});
    }
    if (!fds.empty() && ::poll(fds.data(), fds.size(), -1) < 0 && errno != EINTR)
      throw std::runtime_error(std::string("study: poll failed: ") + std::strerror(errno));
    for (std::size_t i = 0; i < running.size();) {
      Running& r = running[i];
      if (r.out_fd >= 0) {
        drain(r.out_fd, r.out_buffer);
        forward_lines(r.out_buffer, r.run->label, print, nullptr);
      }
      if (r.err_fd >= 0) {
        drain(r.err_fd, r.err_buffer);
        forward_lines(r.err_buffer, r.run->label, print, &r.last_err_line);
      }
      if (r.out_fd >= 0 || r.err_fd >= 0) {
        ++i;
        continue;
      }
      // Both pipes closed: the child has exited (or closed them, and then waitpid waits for it).
      r.out_buffer += '\n';
      r.err_buffer += '\n';
      forward_lines(r.out_buffer, r.run->label, print, nullptr);
      forward_lines(r.err_buffer, r.run->label, print, &r.last_err_line);
      const int code = reap(r.pid);
      const bool more = r.step < r.run->then.size();
      if (code == 0 && more && failure.empty()) {
        r = spawn(*r.run, r.step + 1);  // the run's next command, in the same slot
        ++i;
        continue;
      }
      if (code == 0) {
        // A run stopped before its last command (another failed meanwhile) is not done.
        if (r.run->on_success && !more) r.run->on_success();
      } else if (failure.empty()) {
        failure_code = code;
        failure = r.run->label + ": " + step_name(*r.run, r.step) + " exited with code " + std::to_string(code) +
                  (r.last_err_line.empty() ? std::string() : ": " + r.last_err_line);
        // The others are stopped (each child's SIGTERM handler removes its staging folder) and
        // reaped below as their pipes close.
        for (const Running& other : running)
          if (&other != &r) ::kill(other.pid, SIGTERM);
      }
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
    }
  }
  if (failure.empty()) return;
  if (failure_code == 2) throw InputError(failure);
  throw std::runtime_error(failure);
}

}  // namespace millpbm::study
