// Checks every API call makes on the paths it is given, before anything is read or written.
#pragma once

#include <filesystem>
#include <string>

#include "src/common/input_error.h"

namespace millpbm::api {

// A path given where a file is expected. A folder gets its own message: opening one fails with a
// message about reading (or, for std::ifstream on Linux, not at all until the first read).
inline void require_file(const std::string& path, const char* what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path + ": is a directory; expected " + what + " file");
}

}  // namespace millpbm::api
