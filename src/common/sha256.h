// SHA-256 (FIPS 180-4) of a file or of bytes, as lowercase hex: what `sha256sum` prints, so that a
// user can check the data file that a params.csv or a psd.h5 names.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace millpbm {

std::string sha256_hex(std::string_view bytes);
// The hash of the file's bytes; throws InputError naming the file when it cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace millpbm
