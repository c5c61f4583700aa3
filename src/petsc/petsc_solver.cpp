#include "src/solver.h"
extern "C" millpbm::ForwardSolver* millpbm_create_petsc_solver() { return nullptr; }
