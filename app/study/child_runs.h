// Runs DEM variants as child processes, up to N at a time (`millpbm study --jobs N`): each child is
// the millpbm executable itself (`millpbm dem MILL --out DIR ...`), so a variant runs exactly as a
// user's `millpbm dem` would, with its own output set, side checkpoint and interrupt cleanup.
// Every line a child prints is forwarded with the child's label in front ("variant 2 of 3: t =
// 0.2 / 0.5 s (recording), ..., ETA 14 s"), so the study shows the running variants' progress.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace millpbm::study {

// One child process to run.
struct ChildRun {
  std::string label;              // "variant 2 of 3", put in front of each forwarded line
  std::vector<std::string> argv;  // argv[0] is the executable's path
  // Further commands run one after another once the one before exited with 0 (a variant's
  // `millpbm rates` after its `millpbm dem`), with the same label; a failure of any fails the run.
  std::vector<std::vector<std::string>> then;
  // Called in the parent after the last command exited with 0 (the study stamps the variant as done).
  std::function<void()> on_success;
};

// Runs the children, at most `jobs` at a time, in the given order. Each child's stdout and stderr
// lines go to `print` (label in front) as they come; a run's `then` commands follow its first one.
// When a child fails (exit code other than 0, or
// a signal), the children still running are sent SIGTERM and waited for (each removes its staging
// folder), no new child starts, and run_children throws: millpbm::InputError when the child exited
// with 2 (its input was refused), std::runtime_error otherwise, either naming the child's label and
// quoting its last line on stderr ("variant 2 of 3: millpbm dem exited with code 2: ...").
void run_children(const std::vector<ChildRun>& runs, int jobs, const std::function<void(const std::string&)>& print);

}  // namespace millpbm::study
