// Outputs that survive faults. A command writes its whole output set into a staging folder beside
// DIR (".DIR.partial-<pid>") and moves it into place at the end (commit()):
//  - DIR absent, or holding only this command's previous set: one atomic exchange of the two
//    folders (renameat2 RENAME_EXCHANGE), then the old set is removed;
//  - DIR shared with other files (another command's set, such as `rates` writing beside `dem`'s
//    spectra.h5, or files of the user's): the staged files are renamed in one by one and the files
//    of this command's previous set that the new one lacks are removed; other files stay.
// Either way a rerun leaves no file of an earlier run of the same command, and each command lists
// its files in DIR/.millpbm-<command>.files.
//
// SIGINT and SIGTERM (install_interrupt_cleanup()) remove every staging folder and exit with
// 130 / 143, so DIR stays as it was before the run; a signal during commit() waits until the set
// is complete. Single files outside a set (a checkpoint beside DIR) use write_file_atomically().
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace millpbm {

// Blocks SIGINT and SIGTERM in the calling thread (and so in every thread started after it) and
// starts one thread that waits for them, removes the registered staging folders and ends the
// process. Call once, early in main(), before any other thread exists. Child processes inherit
// the blocked mask: unblock_interrupts_in_child() before exec.
void install_interrupt_cleanup();
// Restores the default mask (for a child process between fork and exec).
void unblock_interrupts_in_child();

class OutputSet {
 public:
  // `command` names the set ("predict", "fit", "dem", ...). Nothing under `dir` changes before
  // commit(). Throws InputError when the staging folder cannot be created beside `dir`.
  OutputSet(std::filesystem::path dir, std::string command);
  // Removes the staging folder unless the set was committed.
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  const std::filesystem::path& staging() const { return staging_; }
  // Where to write `name` now (inside the staging folder).
  std::filesystem::path path(const std::string& name) const { return staging_ / name; }
  // Moves the set into place (see above). Throws std::runtime_error naming the folder on failure.
  void commit();

 private:
  std::filesystem::path dir_, staging_;
  std::string command_;
  bool committed_ = false;
};

// Calls write(tmp) with a temporary path next to `target`, then renames it onto `target`. On any
// exception the temporary file is removed and the exception propagates. The temporary path is
// registered for removal on SIGINT/SIGTERM.
void write_file_atomically(const std::filesystem::path& target, const std::function<void(const std::filesystem::path&)>& write);

}  // namespace millpbm
