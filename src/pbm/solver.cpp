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

const std::vector<SolverModel>& solver_models() {
  static const std::vector<SolverModel> table{
      {"cvode", "SUNDIALS CVODES BDF with the structured O(n) Newton solve (the default)", make_cvode_solver, true, false},
      {"petsc", "PETSc TS (a plugin loaded on first use); takes PETSc's -ts_* options", load_petsc_solver, false, true},
      {"reid", "the exact solution for constant, distinct rates (first order only)", make_reid_solver, false, false},
  };
  return table;
}

const SolverModel* find_solver_model(std::string_view name) {
  for (const SolverModel& m : solver_models())
    if (name == m.name) return &m;
  return nullptr;
}

std::vector<std::string> solver_names() {
  std::vector<std::string> names;
  for (const SolverModel& m : solver_models()) names.emplace_back(m.name);
  return names;
}

std::unique_ptr<ForwardSolver> make_solver(const std::string& name) {
  if (const SolverModel* m = find_solver_model(name)) return m->make();
  std::string expected;
  for (const std::string& n : solver_names()) expected += (expected.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown solver '" + name + "'; expected one of " + expected);
}

}  // namespace millpbm
