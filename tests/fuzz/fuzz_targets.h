// The fuzz targets of issue 8 as plain functions, so that the libFuzzer entry points
// (fuzz_entry.cpp) and the regression test (regression_test.cpp) call the same code. Each feeds one
// input to one reader; an InputError is the reader's correct answer to bad input and is swallowed,
// anything else (another exception, a crash, a sanitizer report) is a bug. Each returns true when
// the reader refused the input (an InputError), false when it accepted it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace millpbm::fuzz {

bool case_toml(const std::uint8_t* data, std::size_t size);      // millpbm::parse_case
bool mill_toml(const std::uint8_t* data, std::size_t size);      // dem::load_mill_config (temp file)
bool material_toml(const std::uint8_t* data, std::size_t size);  // load_vogel_peukert_material (temp file)
bool psd_csv(const std::uint8_t* data, std::size_t size);        // estimation::parse_psd_text
bool params_csv(const std::uint8_t* data, std::size_t size);     // millpbm::parse_params_csv, then parse_case with them
bool spectra_h5(const std::uint8_t* data, std::size_t size);     // dem::read_spectra_h5 (temp file)
// The same reader in process on a file of either HDF5 format: for the regression inputs, which
// were faults of our reader in files of the older format (not libhdf5's).
bool spectra_h5_any_format(const std::uint8_t* data, std::size_t size);
bool study_toml(const std::uint8_t* data, std::size_t size);     // study::parse_study (base mill in a temp folder)
bool impacts_csv(const std::uint8_t* data, std::size_t size);    // dem::import_impact_table (temp file), then rates

// A per-process temporary file holding `data`, rewritten on each call; `suffix` e.g. ".toml".
std::string write_temp(const std::uint8_t* data, std::size_t size, const std::string& suffix);

}  // namespace millpbm::fuzz
