// Shared objects that millpbm opens on demand (the `fit` module, the PETSc back end), so that a
// command loads only what it uses.
#pragma once

namespace millpbm {

// Opens `file_name` from the lib/ folder beside the running executable (build/lib/ in a build
// tree), so the executable needs no RUNPATH and the loader searches nothing at start-up. The
// handle is never closed: the libraries it brings (PETSc, MPI, Ceres) must outlive their users.
// Throws std::runtime_error with dlerror()'s words. `flags` as for dlopen.
void* open_plugin(const char* file_name, int flags);
// The symbol `name` of an opened plugin; throws std::runtime_error when it is missing.
void* plugin_symbol(void* handle, const char* name, const char* plugin_file_name);

}  // namespace millpbm
