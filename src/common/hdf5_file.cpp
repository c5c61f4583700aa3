#include "src/common/hdf5_file.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace millpbm {
namespace {

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  return id;
}

void set_string_attribute(hid_t obj, const std::string& name, const std::string& value) {
  write_string_attribute(obj, name, value);
}

// The variable-length UTF-8 string type of every string written (the caller closes it).
hid_t variable_utf8() {
  const hid_t type = check(H5Tcopy(H5T_C_S1), "copy a string type");
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  return type;
}

}  // namespace

void write_string_attribute(long long object_id, const std::string& name, const std::string& value) {
  const hid_t type = variable_utf8();
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(static_cast<hid_t>(object_id), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (attr >= 0) {
    const char* text = value.c_str();
    H5Awrite(attr, type, &text);
    H5Aclose(attr);
  }
  H5Sclose(space);
  H5Tclose(type);
  check(attr, "create attribute " + name);
}

std::optional<std::string> read_string_attribute(long long object_id, const std::string& name, std::size_t max_bytes) {
  const hid_t obj = static_cast<hid_t>(object_id);
  if (H5Aexists(obj, name.c_str()) <= 0) return std::nullopt;
  const hid_t attr = H5Aopen(obj, name.c_str(), H5P_DEFAULT);
  if (attr < 0) return std::nullopt;
  std::optional<std::string> out;
  const hid_t type = H5Aget_type(attr), space = H5Aget_space(attr);
  // One value only: a vector read into one pointer (or one buffer) would overrun it.
  if (type >= 0 && space >= 0 && H5Tget_class(type) == H5T_STRING && H5Sget_simple_extent_npoints(space) == 1) {
    if (H5Tis_variable_str(type) > 0) {
      const hid_t memory = variable_utf8();
      char* text = nullptr;
      if (H5Aread(attr, memory, &text) >= 0 && text) {
        const std::size_t n = std::strlen(text);
        if (n <= max_bytes) out = std::string(text, n);
        H5free_memory(text);
      }
      H5Tclose(memory);
    } else {
      const std::size_t stored = H5Tget_size(type);
      if (stored > 0 && stored <= max_bytes) {
        std::string text(stored + 1, '\0');  // room for a terminator the file may not store
        const hid_t memory = H5Tcopy(H5T_C_S1);
        H5Tset_size(memory, stored + 1);
        if (H5Aread(attr, memory, text.data()) >= 0) {
          text.erase(std::find(text.begin(), text.end(), '\0'), text.end());
          out = std::move(text);
        }
        H5Tclose(memory);
      }
    }
  }
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  H5Aclose(attr);
  return out;
}

long long create_checksummed_hdf5(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions, not stderr noise
  const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(access, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
  H5Pclose(access);
  return check(file, "create " + path.string());
}

bool has_checksummed_metadata(const std::filesystem::path& path) {
  // The signature, then the superblock version byte (HDF5 file format specification, §II.A).
  static constexpr char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::ifstream in(path, std::ios::binary);
  char head[9] = {};
  if (!in.read(head, sizeof head)) return false;
  return std::equal(kSignature, kSignature + 8, head) && static_cast<unsigned char>(head[8]) >= 2;
}

Hdf5File::Hdf5File(const std::filesystem::path& path) : id_(create_checksummed_hdf5(path)) {}

Hdf5File::~Hdf5File() { H5Fclose(static_cast<hid_t>(id_)); }

void Hdf5File::create_group(const std::string& name) {
  H5Gclose(check(H5Gcreate2(static_cast<hid_t>(id_), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name));
}

void Hdf5File::write(const std::string& name, const std::vector<double>& data, const std::string& unit, std::size_t rows,
                     std::size_t cols) {
  hsize_t dims[2] = {rows ? rows : data.size(), cols};
  if (rows && rows * cols != data.size()) throw std::logic_error("HDF5 write: shape does not match data for " + name);
  const hid_t space = H5Screate_simple(rows ? 2 : 1, dims, nullptr);
  const hid_t set = check(H5Dcreate2(static_cast<hid_t>(id_), name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT,
                                     H5P_DEFAULT, H5P_DEFAULT), "create dataset " + name);
  if (!data.empty()) H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  if (!unit.empty()) set_string_attribute(set, "unit", unit);
  H5Dclose(set);
  H5Sclose(space);
}

void Hdf5File::write_ints(const std::string& name, const std::vector<long long>& data, const std::string& unit) {
  hsize_t dims[1] = {data.size()};
  const hid_t space = H5Screate_simple(1, dims, nullptr);
  const hid_t set = check(H5Dcreate2(static_cast<hid_t>(id_), name.c_str(), H5T_NATIVE_LLONG, space, H5P_DEFAULT,
                                     H5P_DEFAULT, H5P_DEFAULT), "create dataset " + name);
  if (!data.empty()) H5Dwrite(set, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  if (!unit.empty()) set_string_attribute(set, "unit", unit);
  H5Dclose(set);
  H5Sclose(space);
}

void Hdf5File::write_strings(const std::string& name, const std::vector<std::string>& data) {
  std::vector<const char*> ptrs;
  for (const auto& s : data) ptrs.push_back(s.c_str());
  const hid_t type = variable_utf8();
  hsize_t dims[1] = {data.size()};
  const hid_t space = H5Screate_simple(1, dims, nullptr);
  const hid_t set = check(H5Dcreate2(static_cast<hid_t>(id_), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT,
                                     H5P_DEFAULT), "create dataset " + name);
  if (!data.empty()) {
    // Variable-length strings go through HDF5's type conversion, whose buffers default to 1 MiB
    // each, allocated (and zeroed page by page) on every write: sized to the data, writing the
    // fit's few short string lists costs microseconds instead of ~10 ms of page faults.
    const hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
    H5Pset_buffer(transfer, std::max<std::size_t>(4096, 64 * data.size()), nullptr, nullptr);
    H5Dwrite(set, type, H5S_ALL, H5S_ALL, transfer, ptrs.data());
    H5Pclose(transfer);
  }
  H5Dclose(set);
  H5Sclose(space);
  H5Tclose(type);
}

void Hdf5File::attribute(const std::string& object, const std::string& name, const std::string& value) {
  const hid_t obj = check(H5Oopen(static_cast<hid_t>(id_), object.c_str(), H5P_DEFAULT), "open " + object);
  set_string_attribute(obj, name, value);
  H5Oclose(obj);
}

void Hdf5File::attribute(const std::string& object, const std::string& name, double value) {
  const hid_t obj = check(H5Oopen(static_cast<hid_t>(id_), object.c_str(), H5P_DEFAULT), "open " + object);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = check(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), "create attribute " + name);
  H5Awrite(attr, H5T_NATIVE_DOUBLE, &value);
  H5Aclose(attr);
  H5Sclose(space);
  H5Oclose(obj);
}

}  // namespace millpbm
