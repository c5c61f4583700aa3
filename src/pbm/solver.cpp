#include "src/pbm/solver.h"

#include <dlfcn.h>

#include <stdexcept>

namespace millpbm {
namespace {

// The plugin sits in lib/ beside the executable's directory or is found through the RPATH of
// libmillpbm_core; dlopen searches both with the bare name.
std::unique_ptr<ForwardSolver> load_petsc_solver() {
  void* handle = dlopen("libmillpbm_petsc.so", RTLD_NOW | RTLD_GLOBAL);
  if (!handle) throw std::runtime_error(std::string("cannot load the PETSc back end: ") + dlerror());
  auto create = reinterpret_cast<CreateSolverFunction>(dlsym(handle, kPetscPluginSymbol));
  if (!create) throw std::runtime_error(std::string("PETSc back end has no entry point: ") + dlerror());
  // The handle is never closed: PETSc and MPI must stay loaded until their finalisers have run.
  return std::unique_ptr<ForwardSolver>(create());
}

}  // namespace

std::vector<std::string> solver_names() { return {"cvode", "petsc", "reid"}; }

std::unique_ptr<ForwardSolver> make_solver(const std::string& name) {
  if (name == "cvode") return make_cvode_solver();
  if (name == "reid") return make_reid_solver();
  if (name == "petsc") return load_petsc_solver();
  throw std::invalid_argument("unknown solver '" + name + "'; expected cvode, petsc or reid");
}

}  // namespace millpbm
