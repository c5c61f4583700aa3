// Writes a forward prediction: DIR/psd.csv (columns time_min,class,upper_um,lower_um,mass_fraction,
// class counted from 1 at the coarsest, the pan's lower_um 0), DIR/psd_stats.csv (exactly
// time_min,x10_um,x50_um,x80_um, src/pbm/size_statistics.h; nan in the pan) and DIR/psd.h5 (SI, a
// unit on every dataset; layout in README.md). The CSVs are in the lab units of the case file
// (docs/science.md, "Units in files").
#pragma once

#include <filesystem>

#include "src/pbm/case_file.h"
#include "src/pbm/solver.h"

namespace millpbm {

// Writes the files into `out_dir`, which exists: the staging folder of the command's OutputSet
// (src/common/output_set.h), which moves the whole set into place. Throws InputError when the
// folder cannot be written.
// `params_file` and `params_sha256` (may be empty): the params.csv of `--params` and its SHA-256,
// recorded in psd.h5 beside the effective case (GrindingCase::effective_text) as `case_text`.
void write_prediction(const std::filesystem::path& out_dir, const GrindingCase& grinding_case, const Trajectory& trajectory,
                      const SolverOptions& options, const std::string& params_file = "",
                      const std::string& params_sha256 = "");

}  // namespace millpbm
