// The one HDF5 layer (src/common/hdf5_file.h): every string is variable-length UTF-8, read back
// through the HDF5 C API (H5Tis_variable_str, H5Tget_cset), and fixed-length strings of older
// files still read.
#include "src/common/hdf5_file.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("millpbm_hdf5_" + std::to_string(::getpid()) + "_" + name + ".h5");
}

// Type class, variable-length flag and character set of an attribute or a dataset's type.
struct StringType {
  bool is_string = false, variable = false, utf8 = false;
};
StringType describe(hid_t type) {
  StringType s;
  s.is_string = H5Tget_class(type) == H5T_STRING;
  s.variable = H5Tis_variable_str(type) > 0;
  s.utf8 = H5Tget_cset(type) == H5T_CSET_UTF8;
  H5Tclose(type);
  return s;
}

TEST(Hdf5File, EveryStringIsVariableLengthUtf8) {
  const fs::path path = temp_file("strings");
  {
    millpbm::Hdf5File f(path);
    f.create_group("/parameters");
    f.write("/parameters/value", {0.8, 1.2}, "1/min");
    f.write_strings("/parameters/name", {"a_per_min", "alpha", "µ_um"});
    f.attribute("/", "command_line", "millpbm fit data.csv --out d (σ = 1 %)");
    f.attribute("/", "empty", "");
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t set = H5Dopen2(file, "/parameters/name", H5P_DEFAULT);
  const StringType names = describe(H5Dget_type(set));
  EXPECT_TRUE(names.is_string && names.variable && names.utf8);
  H5Dclose(set);
  for (const auto& [object, attr] : std::vector<std::pair<const char*, const char*>>{
           {"/", "command_line"}, {"/", "empty"}, {"/parameters/value", "unit"}}) {
    const hid_t obj = H5Oopen(file, object, H5P_DEFAULT);
    const hid_t a = H5Aopen(obj, attr, H5P_DEFAULT);
    const StringType t = describe(H5Aget_type(a));
    EXPECT_TRUE(t.is_string) << object << "@" << attr;
    EXPECT_TRUE(t.variable) << object << "@" << attr;
    EXPECT_TRUE(t.utf8) << object << "@" << attr;
    H5Aclose(a);
    H5Oclose(obj);
  }
  // Read back, UTF-8 intact.
  const hid_t root = H5Oopen(file, "/", H5P_DEFAULT);
  EXPECT_EQ(millpbm::read_string_attribute(root, "command_line", 1 << 20),
            std::optional<std::string>("millpbm fit data.csv --out d (σ = 1 %)"));
  EXPECT_EQ(millpbm::read_string_attribute(root, "empty", 1 << 20), std::optional<std::string>(""));
  EXPECT_EQ(millpbm::read_string_attribute(root, "absent", 1 << 20), std::nullopt);
  EXPECT_EQ(millpbm::read_string_attribute(root, "command_line", 10), std::nullopt);  // longer than allowed
  H5Oclose(root);
  H5Fclose(file);
  fs::remove(path);
}

// A fixed-length attribute (what spectra.h5 files of earlier versions hold) still reads, and a
// non-scalar string attribute is refused rather than read into one pointer.
TEST(Hdf5File, FixedLengthAndNonScalarStringAttributes) {
  const fs::path path = temp_file("fixed");
  const hid_t file = millpbm::create_checksummed_hdf5(path);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, 5);
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  const hid_t scalar = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(file, "engine", type, scalar, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, "built");
  H5Aclose(a);
  hsize_t two[1] = {2};
  const hid_t vector = H5Screate_simple(1, two, nullptr);
  const hid_t b = H5Acreate2(file, "pair", type, vector, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(b, type, "steelglass");
  H5Aclose(b);
  EXPECT_EQ(millpbm::read_string_attribute(file, "engine", 100), std::optional<std::string>("built"));
  EXPECT_EQ(millpbm::read_string_attribute(file, "pair", 100), std::nullopt);
  H5Sclose(vector);
  H5Sclose(scalar);
  H5Tclose(type);
  H5Fclose(file);
  fs::remove(path);
}

}  // namespace
