// Faster kernels for the serial N_Vector operations CVODES uses on every step. The Debian build's
// reductions run one dependent add per element and its linear sums are not vectorised; with the
// O(n) Newton solve the integrator's own vector work is most of the time, so it matters.
#pragma once

#include <sundials/sundials_nvector.h>

namespace millpbm {

// Replaces the operations of a serial N_Vector (and so of every clone made from it afterwards).
void install_fast_vector_ops(N_Vector v);

// Scalar tolerances for error_weights (CVodeWFtolerances): one pass instead of four.
struct ErrorWeightTolerances {
  sunrealtype relative;
  sunrealtype absolute;
};
// ewt_i = 1 / (rtol |y_i| + atol), the weights CVodeSStolerances would compute.
int error_weights(N_Vector y, N_Vector ewt, void* tolerances);

}  // namespace millpbm
