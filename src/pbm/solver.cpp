#include "src/pbm/solver.h"

#include "src/common/plugin.h"

#include <dlfcn.h>

#include <stdexcept>

namespace millpbm {
namespace {

// The plugin sits in lib/ beside the executable (src/common/plugin.h).
std::unique_ptr<ForwardSolver> load_petsc_solver() {
  void* handle = open_plugin("libmillpbm_petsc.so", RTLD_NOW | RTLD_GLOBAL);
  auto create = reinterpret_cast<CreateSolverFunction>(plugin_symbol(handle, kPetscPluginSymbol, "libmillpbm_petsc.so"));
  return std::unique_ptr<ForwardSolver>(create());
}

}  // namespace

const char* LinearSolverToString(LinearSolver s) { return s == LinearSolver::kKlu ? "klu" : "structured"; }

bool StringToLinearSolver(const std::string& text, LinearSolver* out) {
  if (text == "structured") *out = LinearSolver::kStructured;
  else if (text == "klu") *out = LinearSolver::kKlu;
  else return false;
  return true;
}

std::vector<std::string> solver_names() { return {"cvode", "petsc", "reid"}; }

std::unique_ptr<ForwardSolver> make_solver(const std::string& name) {
  if (name == "cvode") return make_cvode_solver();
  if (name == "reid") return make_reid_solver();
  if (name == "petsc") return load_petsc_solver();
  throw std::invalid_argument("unknown solver '" + name + "'; expected cvode, petsc or reid");
}

}  // namespace millpbm
