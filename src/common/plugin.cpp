#include "src/common/plugin.h"

#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace millpbm {

std::filesystem::path helper_executable_path(const char* file_name) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path(".") : exe.parent_path()) / "lib" / file_name;
}

void* open_plugin(const char* file_name, int flags) {
  std::error_code ec;
  const std::filesystem::path candidate = helper_executable_path(file_name);
  if (std::filesystem::exists(candidate, ec))
    if (void* handle = dlopen(candidate.c_str(), flags)) return handle;
  if (void* handle = dlopen(file_name, flags)) return handle;  // the loader's own search path
  throw std::runtime_error(std::string("cannot load ") + file_name + ": " + dlerror());
}

void* plugin_symbol(void* handle, const char* name, const char* plugin_file_name) {
  void* symbol = dlsym(handle, name);
  if (!symbol) throw std::runtime_error(std::string(plugin_file_name) + " has no entry point " + name);
  return symbol;
}

}  // namespace millpbm
