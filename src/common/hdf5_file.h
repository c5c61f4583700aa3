// A thin RAII layer over the HDF5 C API for the result files. Atomic writing is in
// src/common/output_set.h.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace millpbm {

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
  void write_ints(const std::string& name, const std::vector<long long>& data);
  void write_strings(const std::string& name, const std::vector<std::string>& data);
  void attribute(const std::string& object, const std::string& name, const std::string& value);
  void attribute(const std::string& object, const std::string& name, double value);

 private:
  long long id_;  // hid_t, kept opaque so this header does not pull in hdf5.h
};

}  // namespace millpbm
