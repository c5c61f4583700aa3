// Writing a fit: DIR/params.csv, DIR/rates.csv, DIR/fit.h5, DIR/report.html (self-contained, with
// inline SVG) and the stdout summary. Layouts are in estimation/README.md.
#pragma once

#include <filesystem>
#include <string>

#include "estimation/dem_spectra.h"
#include "estimation/fit.h"
#include "estimation/psd_data.h"

namespace millpbm::estimation {

// Writes params.csv, rates.csv, psd_fit.csv, report.html and fit.h5 into `out_dir`, which exists:
// the staging folder of the command's OutputSet (src/common/output_set.h). Throws InputError when
// the folder cannot be written.
// `dem` (may be null) adds the DEM-predicted k_i to rates.csv and the report.
void write_fit(const std::filesystem::path& out_dir, const MeasuredPsd& data, const FitOptions& options,
               const FitResult& result, const DemRates* dem = nullptr);

// The text of params.csv (exactly name,value,std_error,ci95_low,ci95_high,unit).
std::string params_csv(const FitResult& result);
// The self-contained HTML report.
std::string report_html(const MeasuredPsd& data, const FitOptions& options, const FitResult& result,
                        const DemRates* dem = nullptr);
// The text of rates.csv.
std::string rates_csv(const FitResult& result, const DemRates* dem = nullptr);
// The text of psd_fit.csv: one row per time and sieve class, measured against fitted with the
// model's 95 % interval, the sd used and the weighted residual.
std::string psd_fit_csv(const FitResult& result);
// The summary printed on stdout: cost, iterations, why it stopped, warnings.
std::string summary_text(const FitResult& result);

}  // namespace millpbm::estimation
