// The DEM checkpoint file: a 16-byte magic "MILLPBM-DEM-CK1", then raw values and
// length-prefixed arrays in the order the engine lists them (Simulation::checkpoint_fields in
// dem/checkpoint.cpp, one list for writing and reading). Native-endian: not portable between
// machines. The writer writes the path it is given; where the file must appear whole, the caller
// writes it through millpbm::write_file_atomically or into an OutputSet's staging folder.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace millpbm::dem {

inline constexpr char kCheckpointMagic[16] = "MILLPBM-DEM-CK1";

class CheckpointWriter {
 public:
  // Creates `path` and writes the magic; throws std::runtime_error naming the file.
  explicit CheckpointWriter(const std::string& path);

  template <class T>
  void value(const T& v) {
    os_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void flag(bool b) { value(static_cast<std::uint8_t>(b ? 1 : 0)); }
  template <class T>
  void array(const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    value(n);
    if (n) os_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  }
  // Flushes and closes; throws std::runtime_error naming the file if any write failed.
  void close();

 private:
  std::string path_;
  std::ofstream os_;
};

class CheckpointReader {
 public:
  // Opens `path` and checks the magic; throws InputError naming the file.
  explicit CheckpointReader(const std::string& path);

  const std::string& path() const { return path_; }
  template <class T>
  void value(T& v) {
    is_.read(reinterpret_cast<char*>(&v), sizeof(T));
  }
  void flag(bool& b) {
    std::uint8_t v = 0;
    value(v);
    b = v != 0;
  }
  template <class T>
  void array(std::vector<T>& v) {
    std::uint64_t n = 0;
    value(n);
    check_length(n);
    v.resize(n);
    if (n) is_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  }
  // Throws InputError ("truncated checkpoint") if a read ran past the end.
  void check_complete() const;
  // Whether everything has been read (a part that older checkpoints lack may follow).
  bool at_end() { return is_.peek() == std::char_traits<char>::eof(); }

 private:
  // An array longer than 2^34 elements can only come from a damaged file.
  void check_length(std::uint64_t n) const;

  std::string path_;
  std::ifstream is_;
};

}  // namespace millpbm::dem
