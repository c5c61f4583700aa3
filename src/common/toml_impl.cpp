// toml++'s implementation, compiled once here (TOML_HEADER_ONLY=0 everywhere, see CMakeLists.txt)
// instead of loading Debian's libtomlplusplus.so at every start.
#define TOML_IMPLEMENTATION
// Floats are written with std::to_chars, the shortest text that reads back as the same double
// (0.006, not the 17-digit fallback 0.0060000000000000001), for the mill files a study writes
// (app/study). toml++ turns this off for GCC and Clang only because they lacked floating-point
// to_chars in 2020; GCC >= 11's libstdc++ has it. The switch is read only by toml++'s .inl files,
// which this file alone compiles, so no other translation unit needs it.
#define TOML_FLOAT_CHARCONV 1
#include <toml++/toml.h>
