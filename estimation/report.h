// Writing a fit: DIR/params.csv, DIR/k_fit.csv, DIR/fit.h5, DIR/report.html (self-contained, with
// inline SVG) and the stdout summary. Layouts are in estimation/README.md.
#pragma once

#include <filesystem>
#include <string>

#include "estimation/dem_spectra.h"
#include "estimation/fit.h"
#include "estimation/kinetics_comparison.h"
#include "estimation/psd_data.h"

namespace millpbm::estimation {

// Who made a fit, for the report's first block and fit.h5: the command line as typed, the millpbm
// version and the date (UTC, ISO 8601). Empty fields are left out.
struct FitProvenance {
  std::string command_line, version, date_utc;
  std::string data_sha256 = {};  // SHA-256 of the data file's bytes (src/common/sha256.h), hex; may be empty
};

// Writes params.csv, k_fit.csv, psd_fit.csv, psd_fit_stats.csv, report.html and fit.h5 into `out_dir`, which exists:
// the staging folder of the command's OutputSet (src/common/output_set.h). Throws InputError when
// the folder cannot be written.
// `dem` (may be null) adds the DEM-predicted k_i to k_fit.csv and the report; `comparison` (may be
// null; --compare-kinetics) adds kinetics.csv and the comparison's section of the report.
void write_fit(const std::filesystem::path& out_dir, const MeasuredPsd& data, const FitOptions& options,
               const FitResult& result, const DemRates* dem = nullptr, const KineticsComparison* comparison = nullptr,
               const FitProvenance& provenance = {});

// The text of params.csv (exactly name,value,std_error,ci95_low,ci95_high,unit): the parameters,
// then what `millpbm predict --params` needs besides them to reproduce the fit: the kinetics as a
// flag row `kinetics_<first_order|cushioning|power|distributed_strength>` = 1 and, for κ(F), `kinetics_reference_um`
// (the reference size the fit used, the pan's upper edge by default). Neither was fitted: nan errors.
// Above the header, '#' lines that every reader skips (src/pbm/params_file.h): the fit's status
// ("# status: converged" or "# status: not converged", with Ceres' reason), the command line, the
// data file and its SHA-256, the millpbm version and the date, where `provenance` has them.
std::string params_csv(const FitResult& result, const FitOptions& options, const MeasuredPsd& data,
                       const FitProvenance& provenance = {});
// The text of psd_fit_stats.csv: exactly time_min,x10_um,x50_um,x80_um,source, a row per time for the
// measured and for the fitted distribution (source "measured" or "fitted"), on the sieve grid
// (src/pbm/size_statistics.h: log-linear between class edges, nan in the pan or with missing values).
std::string psd_stats_csv(const FitResult& result);
// The self-contained HTML report.
std::string report_html(const MeasuredPsd& data, const FitOptions& options, const FitResult& result,
                        const DemRates* dem = nullptr, const KineticsComparison* comparison = nullptr,
                        const FitProvenance& provenance = {});
// What k_i means under a kinetics: "" for first order, "initial rate at F = 0" under κ(F), ...
std::string rate_meaning(KineticsForm kinetics);
// The text of k_fit.csv.
std::string rates_csv(const FitResult& result, const DemRates* dem = nullptr);
// The text of psd_fit.csv: one row per time and sieve class, measured against fitted with the
// model's 95 % interval, the sd used and the weighted residual.
std::string psd_fit_csv(const FitResult& result);
// The summary printed on stdout: cost, iterations, why it stopped, warnings.
std::string summary_text(const FitResult& result);
// The comparison's lines of the summary: a row per candidate and the verdict on first order.
std::string comparison_summary_text(const KineticsComparison& comparison);

}  // namespace millpbm::estimation
