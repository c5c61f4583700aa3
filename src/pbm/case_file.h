// Case files (TOML) for forward predictions: grid, selection, breakage, kinetics, feed, output
// times. The format is documented in README.md ("Case files"). Every error is an InputError that
// names the file, the key and its line, and what was expected.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "src/pbm/batch_grinding.h"

namespace millpbm {

struct CaseReadOptions {
  // Rescale a feed that does not sum to 1 instead of refusing it.
  bool normalize_feed = false;
  // Parameter values that replace the case file's, by their registry names (src/pbm/parameters.h;
  // params.csv of `millpbm fit`), in file units. A free-k fit's k_<i>_per_min turn the selection
  // into a rate table, a free-b fit's B_<i>_1 the breakage into its normalisable B; a name that is
  // no parameter of the case's models is an InputError naming `overrides_source`.
  std::vector<std::pair<std::string, double>> parameter_overrides;
  std::string overrides_source;
};

// A value of the case that an override (`predict --params`) replaced.
struct ParameterReplacement {
  std::string name;      // registry name (a_per_min, k_3_per_min)
  std::string case_key;  // dotted key of the case file (selection.a_per_min)
  double old_value;      // NaN where the case file does not give it (a fit's k_<i>, B_<i>_1 rows)
  double new_value;
  int line = 0;          // the key's line in the case file; 0 where it has none
};

struct GrindingCase {
  std::filesystem::path source;
  std::string source_text;                      // the case file as read, stored with the results
  std::shared_ptr<const BatchGrindingModel> model;
  std::vector<double> feed_mass_fraction;       // one per class, sums to 1
  std::vector<double> times_s;                  // output times, the first is the start
  // Optional sieve grid ([output] sieve_upper_um) that the prediction is also aggregated onto.
  std::optional<SizeGrid> sieve_grid;
  // Parameters as the user gave them (name, value, unit), for the results file.
  std::vector<std::tuple<std::string, double, std::string>> parameters;
  std::string selection_model, breakage_model, kinetics_model;
  // Doubts that do not stop a run ("case.toml:2: key 'grid.top_um': ..."), printed by predict:
  // a value plausible in another unit (check_plausible in case_file.cpp has the thresholds).
  std::vector<std::string> warnings;
  // What the overrides replaced, in the order read, and the case actually run: source_text with
  // each replaced key's value rewritten on its line (and the old value in a comment), the values
  // that have no key in the case file listed in a comment block at the end. Equal to source_text
  // without overrides.
  std::vector<ParameterReplacement> replaced;
  std::string effective_text;
};

GrindingCase read_case_file(const std::filesystem::path& path, const CaseReadOptions& options = {});
// The same from text already in memory; `path` is used in messages only.
GrindingCase parse_case(const std::string& text, const std::filesystem::path& path, const CaseReadOptions& options = {});

}  // namespace millpbm
