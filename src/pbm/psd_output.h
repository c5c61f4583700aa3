// Writes a forward prediction: DIR/psd.csv (columns time_s,class,upper_m,lower_m,mass_fraction,
// class counted from 1 at the coarsest, the pan's lower_m 0), DIR/psd_stats.csv (exactly
// time_s,x10_m,x50_m,x80_m, src/pbm/size_statistics.h; nan in the pan) and DIR/psd.h5 (layout in
// README.md).
#pragma once

#include <filesystem>

#include "src/pbm/case_file.h"
#include "src/pbm/solver.h"

namespace millpbm {

// Writes the files into `out_dir`, which exists: the staging folder of the command's OutputSet
// (src/common/output_set.h), which moves the whole set into place. Throws InputError when the
// folder cannot be written.
void write_prediction(const std::filesystem::path& out_dir, const GrindingCase& grinding_case, const Trajectory& trajectory,
                      const SolverOptions& options);

}  // namespace millpbm
