// A thin RAII layer over the HDF5 C API for the result files. Atomic writing is in
// src/common/output_set.h.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace millpbm {

// Creates (truncates) an HDF5 file in the file format of HDF5 1.8 and later, whose superblock and
// object headers (attributes, dataset shapes and types, links) carry checksums, so that the library
// refuses a damaged header instead of decoding it (libhdf5 1.10.8 crashes on some damaged files in
// the older format, see tests/fuzz/README.md). Readable by every HDF5 since 1.8 (h5py, ParaView,
// MATLAB). Returns the file's hid_t; throws std::runtime_error naming the path.
long long create_checksummed_hdf5(const std::filesystem::path& path);

// True when the file starts with the HDF5 signature and a superblock of version 2 or later (the
// checksummed format above); false for the older format or anything else.
bool has_checksummed_metadata(const std::filesystem::path& path);

// Every string millpbm writes to HDF5 is variable-length UTF-8 (H5T_VARIABLE, H5T_CSET_UTF8), the
// one kind h5py reads as `str` where it reads strings as text at all: attributes (`f.attrs['unit']`
// is 'm', not b'm'); string datasets are read by h5py 3 as bytes whatever their storage, and give
// `str` with `.asstr()` (`f['/parameters/name'].asstr()[()]`).

// A scalar string attribute `name` on the object `object_id` (an hid_t, opaque here).
void write_string_attribute(long long object_id, const std::string& name, const std::string& value);
// A scalar string attribute, variable-length (as written above) or fixed-length (older files);
// nullopt when it is absent, not a scalar string, or longer than `max_bytes` (a damaged file).
std::optional<std::string> read_string_attribute(long long object_id, const std::string& name, std::size_t max_bytes);

class Hdf5File {
 public:
  explicit Hdf5File(const std::filesystem::path& path);  // creates (truncates); throws on failure
  ~Hdf5File();
  Hdf5File(const Hdf5File&) = delete;
  Hdf5File& operator=(const Hdf5File&) = delete;

  void create_group(const std::string& name);
  // 1-D or 2-D (rows × cols, row-major) double dataset; `unit` goes into a "unit" attribute.
  void write(const std::string& name, const std::vector<double>& data, const std::string& unit = "",
             std::size_t rows = 0, std::size_t cols = 0);
  // Whole numbers (counts, indices): a "unit" attribute "1" unless another is given.
  void write_ints(const std::string& name, const std::vector<long long>& data, const std::string& unit = "1");
  void write_strings(const std::string& name, const std::vector<std::string>& data);
  void attribute(const std::string& object, const std::string& name, const std::string& value);
  void attribute(const std::string& object, const std::string& name, double value);

 private:
  long long id_;  // hid_t, kept opaque so this header does not pull in hdf5.h
};

}  // namespace millpbm
