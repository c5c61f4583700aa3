// Writes a forward prediction: DIR/psd.csv (columns time_s,class,upper_m,lower_m,mass_fraction,
// class counted from 1 at the coarsest, the pan's lower_m 0) and DIR/psd.h5 (layout in README.md).
#pragma once

#include <filesystem>

#include "src/case_file.h"
#include "src/solver.h"

namespace millpbm {

// Creates `out_dir` if needed. Both files are written atomically; throws InputError when the folder
// cannot be created or written.
void write_prediction(const std::filesystem::path& out_dir, const GrindingCase& grinding_case, const Trajectory& trajectory,
                      const SolverOptions& options);

}  // namespace millpbm
