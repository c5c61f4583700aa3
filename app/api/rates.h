// The library API of DEM-predicted breakage rates (`millpbm rates`, `millpbm.rates` in Python):
// Vogel–Peukert rates k_i from impact spectra (forms A and B), or the survival of each particle's
// own impact sequence (form sequence), and their output sets. The CLI (app/cli/dem_command.cpp)
// parses its flags into RatesRequest and prints the outcome.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "src/rates/sequence_rates.h"
#include "src/rates/vogel_peukert_rates.h"
#include "src/spectra/spectra.h"

namespace millpbm::api {

// Every field is the CLI option of the same name (`-` written `_`), with the same default.
struct RatesRequest {
  std::string spectra_file, material_file;
  std::optional<VogelPeukertMaterial> material;  // instead of material_file (forms A and B)
  std::string form = "A", energy = "work";
  bool no_threshold = false;
  // form sequence
  std::vector<double> times_s;
  int points = 20;
  double window_start_s = NAN;
  int strength_nodes = 64;
  std::size_t chunk = 65536;
};

struct RatesOutcome {
  std::string form, energy;  // as requested
  // Forms A and B.
  dem::Spectra spectra;
  VogelPeukertMaterial material;
  RateOptions options;
  std::vector<ClassRate> rates;
  // Form sequence.
  std::optional<SequenceResult> sequence;
  std::string sequence_model;    // the material model in words
  std::string sequence_comment;  // the header line of its files
};

// Reads and checks everything, then computes. Throws InputError (OptionError for the options).
RatesOutcome rates(const RatesRequest& request);

// The output set of `millpbm rates --out DIR`: dem_rates.csv (forms A and B) or sequence.csv,
// sequence_rates.csv and sequence.h5 (form sequence), moved into place whole. With `force`, files
// another command's output set claims in out_dir are replaced.
void write_rates(const RatesOutcome& outcome, const std::string& out_dir, bool force = false);

// Refuses an output folder that exists and is not a folder, before any work.
void check_out_dir_usable(const std::string& dir);

}  // namespace millpbm::api
