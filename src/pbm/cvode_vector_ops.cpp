#include "src/pbm/cvode_vector_ops.h"

#include <nvector/nvector_serial.h>

#include <cmath>

namespace millpbm {
namespace {

// AVX2 clones where the processor has it, chosen at load time (GCC function multiversioning), so
// the binary stays portable.
#define MILLPBM_VECTOR_KERNEL __attribute__((target_clones("avx2", "default")))

inline sunrealtype* data(N_Vector v) { return NV_DATA_S(v); }
inline sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }

// Four independent partial sums break the add latency chain and let the compiler vectorise.
MILLPBM_VECTOR_KERNEL sunrealtype weighted_square_sum(N_Vector x, N_Vector w) {
  const sunrealtype* __restrict a = data(x);
  const sunrealtype* __restrict b = data(w);
  const sunindextype n = length(x);
  sunrealtype s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  sunindextype i = 0;
  for (; i + 4 <= n; i += 4) {
    const sunrealtype p0 = a[i] * b[i], p1 = a[i + 1] * b[i + 1], p2 = a[i + 2] * b[i + 2], p3 = a[i + 3] * b[i + 3];
    s0 += p0 * p0;
    s1 += p1 * p1;
    s2 += p2 * p2;
    s3 += p3 * p3;
  }
  for (; i < n; ++i) s0 += (a[i] * b[i]) * (a[i] * b[i]);
  return (s0 + s1) + (s2 + s3);
}

sunrealtype wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(weighted_square_sum(x, w) / static_cast<sunrealtype>(length(x)));
}

// z = a x + b y. Most calls are in place (CVODES' Nordsieck predictor does q(q+1)/2 of them per
// step, z = x): written with restrict on the two distinct arrays, because the compiler's own alias
// check sees z overlapping x there and falls back to the scalar loop.
inline void axpby_in_place(sunrealtype a, sunrealtype* __restrict x, sunrealtype b, const sunrealtype* __restrict y,
                           sunindextype n) {
  for (sunindextype i = 0; i < n; ++i) x[i] = a * x[i] + b * y[i];
}

MILLPBM_VECTOR_KERNEL void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  const sunindextype n = length(x);
  if (x == y) {
    sunrealtype* zd = data(z);
    const sunrealtype* xd = data(x);
    for (sunindextype i = 0; i < n; ++i) zd[i] = (a + b) * xd[i];
  } else if (z == x) {
    axpby_in_place(a, data(x), b, data(y), n);
  } else if (z == y) {
    axpby_in_place(b, data(y), a, data(x), n);
  } else {
    const sunrealtype* __restrict xd = data(x);
    const sunrealtype* __restrict yd = data(y);
    sunrealtype* __restrict zd = data(z);
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
  }
}

MILLPBM_VECTOR_KERNEL void scale(sunrealtype c, N_Vector x, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c * xd[i];
}

MILLPBM_VECTOR_KERNEL void constant(sunrealtype c, N_Vector z) {
  sunrealtype* zd = data(z);
  const sunindextype n = length(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c;
}

// z = Σ_k c_k V_k, in blocks so that z stays in cache while the V_k stream through.
MILLPBM_VECTOR_KERNEL int linear_combination(int nvec, sunrealtype* c, N_Vector* V, N_Vector z) {
  sunrealtype* zd = data(z);
  const sunindextype n = length(z);
  constexpr sunindextype block = 512;
  for (sunindextype lo = 0; lo < n; lo += block) {
    const sunindextype hi = lo + block < n ? lo + block : n;
    const sunrealtype* v0 = data(V[0]);
    if (V[0] != z || c[0] != 1.0)
      for (sunindextype i = lo; i < hi; ++i) zd[i] = c[0] * v0[i];
    for (int k = 1; k < nvec; ++k) {
      const sunrealtype* vk = data(V[k]);
      const sunrealtype ck = c[k];
      for (sunindextype i = lo; i < hi; ++i) zd[i] += ck * vk[i];
    }
  }
  return 0;
}

// Z_k = a_k x + Y_k.
MILLPBM_VECTOR_KERNEL int scale_add_multi(int nvec, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunrealtype* xd = data(x);
  const sunindextype n = length(x);
  for (int k = 0; k < nvec; ++k) {
    const sunrealtype* yd = data(Y[k]);
    sunrealtype* zd = data(Z[k]);
    const sunrealtype ak = a[k];
    for (sunindextype i = 0; i < n; ++i) zd[i] = ak * xd[i] + yd[i];
  }
  return 0;
}

MILLPBM_VECTOR_KERNEL void abs_value(N_Vector x, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = std::abs(xd[i]);
}

MILLPBM_VECTOR_KERNEL void add_constant(N_Vector x, sunrealtype b, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

MILLPBM_VECTOR_KERNEL void product(N_Vector x, N_Vector y, N_Vector z) {
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

}  // namespace

MILLPBM_VECTOR_KERNEL int error_weights(N_Vector y, N_Vector ewt, void* tolerances) {
  const auto* tol = static_cast<const ErrorWeightTolerances*>(tolerances);
  const sunrealtype* yd = data(y);
  sunrealtype* wd = data(ewt);
  const sunindextype n = length(y);
  for (sunindextype i = 0; i < n; ++i) wd[i] = 1.0 / (tol->relative * std::abs(yd[i]) + tol->absolute);
  return 0;
}

void install_fast_vector_ops(N_Vector v) {
  N_VEnableFusedOps_Serial(v, SUNTRUE);
  v->ops->nvwrmsnorm = wrms_norm;
  v->ops->nvwsqrsumlocal = weighted_square_sum;
  v->ops->nvlinearsum = linear_sum;
  v->ops->nvscale = scale;
  v->ops->nvconst = constant;
  v->ops->nvlinearcombination = linear_combination;
  v->ops->nvscaleaddmulti = scale_add_multi;
  v->ops->nvabs = abs_value;
  v->ops->nvaddconst = add_constant;
  v->ops->nvprod = product;
}

}  // namespace millpbm
