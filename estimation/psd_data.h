// Measured particle size distributions over grinding time (docs/science.md §8): the data a fit is made
// to. Two text layouts are read (both documented in estimation/README.md):
//  - class table:  `# quantity: ...` then `upper_um,lower_um,t_<x>_min,...[,sd_t_<x>_min,...]`;
//  - sieve table:  `# quantity: ...`, `# top_size_um: ...` then `aperture_um,t_<x>_min,...`, one row
//    per sieve (the mass retained on it), the pan as aperture 0; a passing table may leave the pan
//    row out (the pan is then the finest row's passing value);
//  - laser-diffraction table (`volume_percent`): `size_um,t_<x>_min,...`, one row per bin edge,
//    the value on a row the volume % of the bin from that edge up to the next coarser one (the
//    coarsest edge's value empty or 0); empty bins at both ends are dropped, the bins below the
//    finest one with volume become the pan.
//  Both in the dialects labs export: a UTF-8 BOM, CRLF, `,` `;` or tab between fields (with `;`,
//  decimal commas), quoted fields, trailing empty columns and empty rows; sizes in _um, _mm or _m
//  (the column name says), times in t_<x>_min, t_<x>_s or t_<x>_h (a decimal comma too:
//  t_0,5_min); rows coarsest or finest first.
//  - HDF5: `times_s` (or `times_min`), `upper_edges_m` (or `grid/upper_m`, as `millpbm predict`
//    writes it) and `mass_fraction` [time][class], optionally `std_dev`; so a prediction's psd.h5
//    can be fitted directly.
// Every error is an InputError naming the file and the line and column (or the dataset and index).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "src/common/size_grid.h"

namespace millpbm::estimation {

struct PsdReadOptions {
  // Rescale every time's distribution to sum to 1 instead of refusing a sum off by more than 2 %.
  bool normalize = false;
  // Field separator of a text table: ',', ';' or '\t'; 0 (the default) detects it from the header
  // line. With ';' a comma inside a number is its decimal separator.
  char delimiter = 0;
  // The quantity of a text table that has no `# quantity:` line (one of psd_quantities()); empty
  // (the default): the file must declare it. A file that declares another one is refused.
  std::string quantity;
  // Data without a t = 0 column: the earliest measured time is the feed, and every time is shifted
  // by it (MeasuredPsd::time_shift_s; a warning says so). Otherwise such a file is refused.
  bool feed_from_first_time = false;
};

// Mass fractions per sieve class (coarsest first, the pan last) at each measured time; the first
// time is 0 (the feed). Values that were left empty in the file are NaN and give no residual.
struct MeasuredPsd {
  std::filesystem::path source;
  std::string quantity;                            // as declared in the file, e.g. "retained_fraction"
  std::vector<double> upper_edges_m;               // one per class; the pan's lower edge is 0
  std::vector<double> times_s;                     // strictly increasing, times_s[0] == 0
  std::vector<std::vector<double>> mass_fraction;  // [time][class], each time sums to 1
  // Standard deviations in mass fraction, [time][class]; empty when the file gives none.
  std::vector<std::vector<double>> std_dev;
  // Sum of each time's values before conversion, in the file's quantity (for the report).
  std::vector<double> raw_sums;
  // The text file's comment lines (without '#'), in order: where the data come from (instrument,
  // paper, or the command that made them, and whether they are synthetic). The report shows them.
  std::vector<std::string> comments;
  // Doubts about the data that do not stop a fit (sizes that look like the wrong unit), each a
  // sentence naming the file; the fit's summary and report show them.
  std::vector<std::string> warnings;
  // What was subtracted from the file's times (PsdReadOptions::feed_from_first_time), 0 otherwise:
  // times_s[k] + time_shift_s is the time the file gives.
  double time_shift_s = 0.0;

  std::size_t classes() const { return upper_edges_m.size(); }
  SizeGrid grid() const { return SizeGrid::from_upper_edges(upper_edges_m); }
};

// Reads any layout: HDF5 by its signature, text by the first column name (upper_um or aperture_um).
MeasuredPsd read_psd_file(const std::filesystem::path& path, const PsdReadOptions& options = {});
// The same from text in memory; `path` is used in messages only.
MeasuredPsd parse_psd_text(const std::string& text, const std::filesystem::path& path,
                           const PsdReadOptions& options = {});

// The quantities a file may declare.
std::vector<std::string> psd_quantities();

}  // namespace millpbm::estimation
