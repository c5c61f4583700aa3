// toml++'s implementation, compiled once here (TOML_HEADER_ONLY=0 everywhere, see CMakeLists.txt)
// instead of loading Debian's libtomlplusplus.so at every start.
#define TOML_IMPLEMENTATION
#include <toml++/toml.h>
