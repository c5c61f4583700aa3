// Shared objects and helper executables that millpbm opens on demand (the PETSc back end, the
// `fit` executable lib/millpbm-fit), so that a command loads only what it uses.
#pragma once

#include <filesystem>

namespace millpbm {

// `file_name` in the lib/ folder beside the running executable (build/lib/ in a build tree): where
// the plugins and the helper executables (lib/millpbm-fit) live.
std::filesystem::path helper_executable_path(const char* file_name);

// Opens `file_name` from that lib/ folder, so the executable needs no RUNPATH and the loader searches nothing at start-up. The
// handle is never closed: the libraries it brings (PETSc, MPI, Ceres) must outlive their users.
// Throws std::runtime_error with dlerror()'s words. `flags` as for dlopen.
void* open_plugin(const char* file_name, int flags);
// The symbol `name` of an opened plugin; throws std::runtime_error when it is missing.
void* plugin_symbol(void* handle, const char* name, const char* plugin_file_name);

}  // namespace millpbm
