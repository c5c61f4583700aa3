#pragma once

#include <stdexcept>

namespace millpbm {

// Bad input from a user's file or command line. The message names the file, the key or line, and
// what was expected; the CLI prints it on one line and exits with code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace millpbm
