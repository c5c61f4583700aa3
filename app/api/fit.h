// The library API of the estimation (`millpbm fit`, `millpbm.fit` in Python): read the measured
// PSDs, fit one kinetics or compare them all, compare with DEM rates, write the output set. The
// CLI (app/cli/fit_command.cpp) parses its flags into FitRequest and prints the outcome.
// Ceres is linked wherever this is (lib/millpbm-fit, the Python module), never into `millpbm`.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimation/dem_spectra.h"
#include "estimation/fit.h"
#include "estimation/kinetics_comparison.h"
#include "estimation/psd_data.h"
#include "estimation/report.h"

namespace millpbm::api {

// Every field is the CLI option of the same name (`-` written `_`), with the same default.
struct FitRequest {
  std::string data_file;                       // measured PSDs; named in messages when `data` is given
  std::optional<estimation::MeasuredPsd> data;  // already read (or made from arrays): used instead of data_file
  std::string model = "austin", spectra, material, spectrum_energy = "work", jacobian = "sensitivities",
              loss = "none", solver = "auto", kinetics = "first-order", spectra_outside = "nearest";
  std::string delimiter, quantity;  // of a text table; empty: detected, or the file's `# quantity:`
  std::map<std::string, double> fix, start;
  std::map<std::string, std::pair<double, double>> bound;
  std::vector<std::string> free;
  double loss_scale = 1.0, relative_error = 0.0, absolute_error = 0.0, kinetics_reference_um = 0.0;
  double rtol = 1e-8, atol = 1e-12;
  double ftol = estimation::FitOptions{}.function_tolerance, xtol = estimation::FitOptions{}.parameter_tolerance,
         gtol = estimation::FitOptions{}.gradient_tolerance;
  int max_iterations = estimation::FitOptions{}.max_iterations;
  std::size_t starts = 0, refine = 1;
  unsigned seed = 1;
  bool normalize = false, sensitivity_error_control = false, compare_kinetics = false, no_profile_intervals = false;
  bool robust_covariance = false;  // --robust-covariance: Wald intervals from the sandwich (HC3)
  bool feed_from_first_time = false;  // data without a t = 0 column: the earliest time is the feed
  // Called with each doubt about the data once it is read, before the fit (which may fail because of it).
  std::function<void(const std::string&)> on_warning;
  // Called after each Latin-hypercube start (estimation::FitOptions::on_start_done).
  std::function<void(std::size_t, std::size_t, const estimation::StartSummary&)> on_start_done;
  // With compare_kinetics: called as each candidate is done (done, of count, the candidate;
  // estimation::KineticsComparisonOptions::on_candidate_done).
  std::function<void(std::size_t, std::size_t, const estimation::KineticsCandidate&)> on_candidate_done;
  // Set (e.g. by a SIGINT handler) to stop: the fit stops at its next iteration; a comparison throws
  // estimation::KineticsComparisonInterrupted with the candidates done by then. Nothing is written.
  const std::atomic<bool>* cancel = nullptr;
};

struct FitOutcome {
  estimation::MeasuredPsd data;
  estimation::FitOptions options;  // as fitted: the preferred kinetics' under compare_kinetics
  estimation::FitResult result;    // the fit, or the lowest AIC's under compare_kinetics
  std::optional<estimation::DemRates> dem;                   // with spectra: the DEM-predicted rates
  std::optional<estimation::KineticsComparison> comparison;  // with compare_kinetics
  std::string data_sha256;  // SHA-256 of the data file's bytes (empty when the data came as arrays)
};

// Reads the data as `millpbm fit` does (PsdReadOptions from the request).
estimation::MeasuredPsd read_psd(const std::string& path, bool normalize = false, const std::string& delimiter = "",
                                 const std::string& quantity = "", bool feed_from_first_time = false);

// Reads and checks everything, then fits. A fit that does not converge returns (result.converged
// false); bad input throws InputError (OptionError for the options).
FitOutcome fit(const FitRequest& request);

// Now, UTC, as 2026-12-20T18:30:05Z (the date of a provenance).
std::string utc_now_iso8601();

// The output set of `millpbm fit --out DIR` (params.csv, rates.csv, psd_fit.csv, psd_stats.csv,
// kinetics.csv under compare_kinetics, fit.h5, report.html), moved into place whole.
// With `force`, files another command's output set claims in out_dir are replaced.
void write_fit(const FitOutcome& outcome, const std::string& out_dir, const estimation::FitProvenance& provenance,
               bool force = false);

// The files write_fit writes, in the order the CLI names them.
std::vector<std::string> fit_output_files(const FitOutcome& outcome);

}  // namespace millpbm::api
