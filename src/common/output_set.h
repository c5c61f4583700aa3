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
// A file of another command is never replaced silently: when DIR holds a name that this command
// writes (src/common/output_names.h, and at commit every staged name) and another command's list
// claims it (report.html of `fit` under `study --out`), the set is refused with an InputError
// (exit 2) naming the file and the command, before anything is computed where the command checks
// early (check_foreign_files); with `force` the file is replaced and leaves the other list.
//
// SIGINT and SIGTERM (install_interrupt_cleanup()) remove every staging folder and exit with
// 130 / 143, so DIR stays as it was before the run; a signal during commit() waits until the set
// is complete and then exits. Single files outside a set (a checkpoint beside DIR) use
// write_file_atomically(), whose temporary file is removed the same way.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace millpbm {

// Installs handlers for SIGINT and SIGTERM that remove the registered staging folders and
// temporary files (with async-signal-safe system calls only) and end the process with 128 + the
// signal. Call once, early in main(); it costs two system calls and starts no thread.
void install_interrupt_cleanup();

class OutputSet {
 public:
  // `command` names the set ("predict", "fit", "dem", ...). Nothing under `dir` changes before
  // commit(). Throws InputError when the staging folder cannot be created beside `dir`.
  // `force`: replace another command's files of the same name (--force) instead of refusing.
  OutputSet(const std::filesystem::path& dir, std::string command, bool force = false);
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
  bool force_ = false;
  bool committed_ = false;
};

// Throws InputError (exit 2) when `dir` holds a file that `command` writes (output_names.h) and
// another command's .millpbm-<other>.files lists it, naming both and --force. Nothing when `dir`
// does not exist. Commands call it before their work, so that a long run is not refused at the end.
void check_foreign_files(const std::filesystem::path& dir, const std::string& command);

// Calls write(tmp) with a temporary path next to `target`, then renames it onto `target`. On any
// exception the temporary file is removed and the exception propagates. The temporary path is
// registered for removal on SIGINT/SIGTERM.
void write_file_atomically(const std::filesystem::path& target, const std::function<void(const std::filesystem::path&)>& write);

}  // namespace millpbm
