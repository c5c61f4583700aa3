#include "src/spectra/spectra.h"
#include "src/common/hdf5_file.h"
#include "src/common/input_error.h"
#include "tests/fuzz/fuzz_targets.h"

namespace {

bool refused_in_process(const std::string& path) {
  try {
    (void)millpbm::dem::read_spectra_h5_in_process(path);
    return false;
  } catch (const millpbm::InputError&) {
    return true;
  }
}

}  // namespace

// millpbm writes spectra.h5 in HDF5's checksummed format (src/common/hdf5_file.h), and
// dem::read_spectra_h5 reads such files in process; files of the older format are read in a child
// process first (libhdf5 1.10.8 crashes on some damaged ones, tests/fuzz/README.md), which this
// target does not fuzz: a fault of ours must show, not be hidden in the child.
bool millpbm::fuzz::spectra_h5(const std::uint8_t* data, std::size_t size) {
  const std::string path = write_temp(data, size, "_spectra.h5");
  return !millpbm::has_checksummed_metadata(path) || refused_in_process(path);
}

bool millpbm::fuzz::spectra_h5_any_format(const std::uint8_t* data, std::size_t size) {
  return refused_in_process(write_temp(data, size, "_spectra.h5"));
}
