#pragma once

#include <string>
#include <vector>

namespace millpbm::cli {

// Removes PETSc options (an argument starting with one of PETSc's option prefixes, and its value
// when the next argument does not start with '-') and everything after a bare "--" from args, and
// returns them in order.
std::vector<std::string> extract_petsc_arguments(std::vector<std::string>& args);
// The arguments taken out in main(), for the commands that hand them to PETSc.
std::vector<std::string>& petsc_arguments();

}  // namespace millpbm::cli
