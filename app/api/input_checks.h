// Checks every API call makes on the paths it is given, before anything is read or written.
#pragma once

#include <filesystem>
#include <string>

#include "src/common/input_error.h"
#include "src/common/output_set.h"

namespace millpbm::api {

// A path given where a file is expected. A folder gets its own message: opening one fails with a
// message about reading (or, for std::ifstream on Linux, not at all until the first read).
inline void require_file(const std::string& path, const char* what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path + ": is a directory; expected " + what + " file");
}

// Before any work: an output folder holding a file of the same name that another command wrote
// is refused (InputError naming the file), unless `force` (then that file is replaced).
inline void check_output_folder(const std::string& dir, const std::string& command, bool force) {
  if (!force) check_foreign_files(dir, command);
}

}  // namespace millpbm::api
