#include "src/pbm/breakage_function.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "src/pbm/selection.h"

namespace millpbm {
namespace {

std::string cls(std::size_t i) { return std::to_string(i + 1); }

}  // namespace

AustinColumnWeight austin_column_weight(double representative_m, double phi, double delta) {
  const double ratio = representative_m / kAustinReferenceSize_m;
  const double scale = delta == 0.0 ? 1.0 : std::pow(ratio, -delta);
  return {phi * scale, scale, -phi * scale * std::log(ratio)};
}

AustinCumulative austin_cumulative(double rho, double representative_m, const AustinBreakageParams& p) {
  const AustinColumnWeight w = austin_column_weight(representative_m, p.phi, p.delta);
  const double rg = std::pow(rho, p.gamma), rb = std::pow(rho, p.beta), log_rho = std::log(rho);
  AustinCumulative c;
  c.value = w.value * rg + (1.0 - w.value) * rb;
  c.d_phi = w.d_phi * (rg - rb);
  c.d_gamma = w.value * rg * log_rho;
  c.d_beta = (1.0 - w.value) * rb * log_rho;
  c.d_delta = w.d_delta * (rg - rb);
  return c;
}

BreakageDistribution BreakageDistribution::austin(const SizeGrid& grid, const AustinBreakageParams& p) {
  if (!(p.gamma > 0.0) || !std::isfinite(p.gamma)) throw std::invalid_argument("gamma must be finite and > 0");
  if (!(p.beta > 0.0) || !std::isfinite(p.beta)) throw std::invalid_argument("beta must be finite and > 0");
  if (!std::isfinite(p.delta)) throw std::invalid_argument("delta must be finite");
  if (!std::isfinite(p.phi)) throw std::invalid_argument("phi must be finite");
  const std::size_t n = grid.size();
  BreakageDistribution d;
  d.n_ = n;
  d.terms_.resize(2);
  for (int t = 0; t < 2; ++t) {
    const double e = t == 0 ? p.gamma : p.beta;
    PowerTerm& term = d.terms_[t];
    term.decay.resize(n);
    term.one_minus_decay.resize(n);
    term.weight.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double rho = grid.lower_to_upper(i);
      // decay = 1 − (1 − rho^e) with 1 − rho^e from expm1: both accurate on very fine grids, and
      // exact complements, so that every column telescopes to a total of 1 (mass conservation).
      const double omd = rho > 0.0 ? -std::expm1(e * std::log(rho)) : 1.0;
      term.decay[i] = 1.0 - omd;
      term.one_minus_decay[i] = 1.0 - term.decay[i];
    }
  }
  std::vector<std::size_t> outside;  // breaking classes whose Φ_j is not in [0, 1]
  for (std::size_t j = 0; j < n; ++j) {
    const double phi_j = austin_column_weight(grid.representative_m(j), p.phi, p.delta).value;
    if (j + 1 < n && !std::isfinite(phi_j))
      throw std::invalid_argument("Phi_j = " + std::to_string(phi_j) + " for class " + cls(j) + " is not finite");
    if (j + 1 < n && !(phi_j >= 0.0 && phi_j <= 1.0)) outside.push_back(j);
    d.terms_[0].weight[j] = j + 1 < n ? phi_j : 0.0;
    d.terms_[1].weight[j] = j + 1 < n ? 1.0 - phi_j : 0.0;
  }
  // Φ_j in [0, 1] makes every b_ij a sum of non-negative terms. Outside it (δ ≠ 0 drives Φ_j above
  // 1 in the fine classes when δ > 0) b_ij = Φ_j g_i + (1 − Φ_j) h_i has terms of both signs and is
  // still non-negative wherever the γ power dominates: B is monotone unless some b_ij < 0, which is
  // what is checked, column by column (O(n − j) each), for those classes only.
  std::vector<double> column(n);
  for (std::size_t j : outside) {
    d.column(j, column);
    for (std::size_t i = j + 1; i < n; ++i)
      if (column[i] < 0.0)
        throw std::invalid_argument("Phi_j = " + std::to_string(d.terms_[0].weight[j]) + " for class " + cls(j) +
                                    " (phi and delta) gives b_" + cls(i) + "," + cls(j) + " = " +
                                    std::to_string(column[i]) + " < 0: B would not be monotone");
  }
  if (!outside.empty()) {
    double largest = d.terms_[0].weight[outside.front()], smallest = largest;
    for (std::size_t j : outside) {
      largest = std::max(largest, d.terms_[0].weight[j]);
      smallest = std::min(smallest, d.terms_[0].weight[j]);
    }
    d.warnings_.push_back("Phi_j = Phi (x_j/1 mm)^-delta lies outside [0, 1] in " + std::to_string(outside.size()) +
                          " classes (" + cls(outside.front()) + " to " + cls(outside.back()) + ", from " +
                          std::to_string(smallest) + " to " + std::to_string(largest) +
                          "): every b_ij is still >= 0, so B is monotone, but Phi_j is no longer a share of the "
                          "fragments");
  }
  return d;
}

BreakageDistribution BreakageDistribution::vogel(const SizeGrid& grid, double exponent_q) {
  if (!(exponent_q > 0.0) || !std::isfinite(exponent_q)) throw std::invalid_argument("q must be finite and > 0");
  BreakageDistribution d = austin(grid, {1.0, exponent_q, exponent_q, 0.0});
  d.terms_.pop_back();  // Φ = 1: the β term carries no mass
  return d;
}

BreakageDistribution BreakageDistribution::tabulated(const SizeGrid& grid, const std::vector<std::vector<double>>& b) {
  const std::size_t n = grid.size();
  if (b.size() != n)
    throw std::invalid_argument("b has " + std::to_string(b.size()) + " rows; the grid has " + std::to_string(n) + " classes");
  std::vector<double> column_sum(n, 0.0);
  BreakageDistribution d;
  d.n_ = n;
  d.row_start_.push_back(0);
  for (std::size_t i = 0; i < n; ++i) {
    if (b[i].size() != n)
      throw std::invalid_argument("b row " + cls(i) + " has " + std::to_string(b[i].size()) + " entries; expected " + std::to_string(n));
    for (std::size_t j = 0; j < n; ++j) {
      const double v = b[i][j];
      if (!std::isfinite(v)) throw std::invalid_argument("b[" + cls(i) + "][" + cls(j) + "] is not finite");
      if (v < 0.0) throw std::invalid_argument("b[" + cls(i) + "][" + cls(j) + "] is negative");
      if (j >= i && v != 0.0)
        throw std::invalid_argument("b[" + cls(i) + "][" + cls(j) + "] must be 0: b is strictly lower triangular (row i receives from coarser column j < i)");
      if (j < i && v != 0.0) {
        d.column_.push_back(j);
        d.value_.push_back(v);
        column_sum[j] += v;
      }
    }
    d.row_start_.push_back(d.column_.size());
  }
  for (std::size_t j = 0; j + 1 < n; ++j)
    if (std::abs(column_sum[j] - 1.0) > 1e-12)
      throw std::invalid_argument("b column " + cls(j) + " sums to " + std::to_string(column_sum[j]) +
                                  "; every breaking column must sum to 1 within 1e-12");
  return d;
}

double BreakageDistribution::cumulative(std::size_t i, std::size_t j) const {
  if (i <= j) return 1.0;
  if (structured()) {
    // B_ij = Σ_t w_t(j) Π_{l=j+1}^{i-1} decay_t(l)
    double total = 0.0;
    for (const PowerTerm& t : terms_) {
      double ratio = 1.0;
      for (std::size_t l = j + 1; l < i; ++l) ratio *= t.decay[l];
      total += t.weight[j] * ratio;
    }
    return total;
  }
  double total = 0.0;
  for (std::size_t l = i; l < n_; ++l) total += b(l, j);
  return total;
}

double BreakageDistribution::b(std::size_t i, std::size_t j) const {
  if (i <= j) return 0.0;
  if (structured()) {
    double total = 0.0;
    for (const PowerTerm& t : terms_) {
      double ratio = 1.0;
      for (std::size_t l = j + 1; l < i; ++l) ratio *= t.decay[l];
      total += t.weight[j] * ratio * t.one_minus_decay[i];
    }
    return total;
  }
  for (std::size_t p = row_start_[i]; p < row_start_[i + 1]; ++p)
    if (column_[p] == j) return value_[p];
  return 0.0;
}

void BreakageDistribution::column(std::size_t j, std::span<double> out) const {
  std::fill(out.begin(), out.end(), 0.0);
  if (!structured()) {
    for (std::size_t i = j + 1; i < n_; ++i) out[i] = b(i, j);
    return;
  }
  for (const PowerTerm& t : terms_) {
    double ratio = t.weight[j];  // w_t(j) Π_{l=j+1}^{i-1} decay_t(l), built up as i grows
    for (std::size_t i = j + 1; i < n_; ++i) {
      out[i] += ratio * t.one_minus_decay[i];
      ratio *= t.decay[i];
    }
  }
}

void BreakageDistribution::birth(std::span<const double> v, std::span<double> out) const {
  if (!structured()) {
    for (std::size_t i = 0; i < n_; ++i) {
      double sum = 0.0;
      for (std::size_t p = row_start_[i]; p < row_start_[i + 1]; ++p) sum += value_[p] * v[column_[p]];
      out[i] = sum;
    }
    return;
  }
  // Running sums Q_t(i) = decay_t(i) Q_t(i−1) + w_t(i) v_i; birth_i = Σ_t (1 − decay_t(i)) Q_t(i−1).
  if (terms_.size() == 2) {
    const PowerTerm& g = terms_[0];
    const PowerTerm& h = terms_[1];
    double qg = 0.0, qh = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
      out[i] = g.one_minus_decay[i] * qg + h.one_minus_decay[i] * qh;
      qg = g.decay[i] * qg + g.weight[i] * v[i];
      qh = h.decay[i] * qh + h.weight[i] * v[i];
    }
    return;
  }
  const PowerTerm& g = terms_[0];
  double qg = 0.0;
  for (std::size_t i = 0; i < n_; ++i) {
    out[i] = g.one_minus_decay[i] * qg;
    qg = g.decay[i] * qg + g.weight[i] * v[i];
  }
}

void BreakageDistribution::solve_lower(std::span<const double> s, std::span<const double> c, std::span<double> y) const {
  if (!structured()) {
    for (std::size_t i = 0; i < n_; ++i) {
      double sum = c[i];
      for (std::size_t p = row_start_[i]; p < row_start_[i + 1]; ++p) sum += value_[p] * s[column_[p]] * y[column_[p]];
      y[i] = sum / (1.0 + s[i]);
    }
    return;
  }
  // The recurrence through the running sums is the critical path: the reciprocal and the scaled
  // weights do not depend on it, so they are written to be computed ahead (out of order), and the
  // chain per class is one multiply-add deep for each sum.
  if (terms_.size() == 2) {
    const double* __restrict dg = terms_[0].decay.data();
    const double* __restrict og = terms_[0].one_minus_decay.data();
    const double* __restrict wg = terms_[0].weight.data();
    const double* __restrict dh = terms_[1].decay.data();
    const double* __restrict oh = terms_[1].one_minus_decay.data();
    const double* __restrict wh = terms_[1].weight.data();
    double qg = 0.0, qh = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
      const double inv = 1.0 / (1.0 + s[i]);
      const double sv = s[i] * inv;
      const double total = c[i] + og[i] * qg + oh[i] * qh;
      y[i] = total * inv;
      qg = dg[i] * qg + (wg[i] * sv) * total;
      qh = dh[i] * qh + (wh[i] * sv) * total;
    }
    return;
  }
  const PowerTerm& g = terms_[0];
  double qg = 0.0;
  for (std::size_t i = 0; i < n_; ++i) {
    const double inv = 1.0 / (1.0 + s[i]);
    const double total = c[i] + g.one_minus_decay[i] * qg;
    y[i] = total * inv;
    qg = g.decay[i] * qg + (g.weight[i] * s[i] * inv) * total;
  }
}

namespace {

struct TwoTerms {
  const double *dg, *og, *wg, *dh, *oh, *wh;
};

// Eight lanes (vectors) at a time, lanes [first, first + lanes) of the interleaved data, their running
// sums in registers (two 4-wide vectors per term, GCC vector extensions): each lane's sums are a
// serial chain, the lanes' are not. A group of fewer than eight lanes is padded through a buffer.
// Birth: out = B v + self·v (self = −1 gives (B − I) v). Solve: (I + diag(s) − B diag(s)) y = c.
using Lane4 = double __attribute__((vector_size(32)));

template <bool kSolve>
__attribute__((always_inline)) inline void two_term_group(const TwoTerms& t, std::size_t n, const double* s,
                                                          double self, std::size_t width, std::size_t lanes,
                                                          const double* in, double* out) {
  Lane4 qg0 = {}, qg1 = {}, qh0 = {}, qh1 = {};
  const bool full = lanes == 8;
  for (std::size_t i = 0; i < n; ++i) {
    const double* x = in + i * width;
    double* y = out + i * width;
    alignas(32) double pad[8] = {};
    if (!full) {
      for (std::size_t b = 0; b < lanes; ++b) pad[b] = x[b];
      x = pad;
    }
    // memcpy, not a cast: no alignment or aliasing assumption (and no vector passed to a function).
    Lane4 x0, x1;
    __builtin_memcpy(&x0, x, sizeof x0);
    __builtin_memcpy(&x1, x + 4, sizeof x1);
    const double og = t.og[i], oh = t.oh[i], dg = t.dg[i], dh = t.dh[i];
    Lane4 r0, r1;
    if constexpr (kSolve) {
      const double inv = 1.0 / (1.0 + s[i]), sv = s[i] * inv, ag = t.wg[i] * sv, ah = t.wh[i] * sv;
      const Lane4 total0 = x0 + og * qg0 + oh * qh0, total1 = x1 + og * qg1 + oh * qh1;
      r0 = total0 * inv;
      r1 = total1 * inv;
      qg0 = dg * qg0 + ag * total0;
      qg1 = dg * qg1 + ag * total1;
      qh0 = dh * qh0 + ah * total0;
      qh1 = dh * qh1 + ah * total1;
    } else {
      const double wg = t.wg[i], wh = t.wh[i];
      r0 = og * qg0 + oh * qh0 + self * x0;
      r1 = og * qg1 + oh * qh1 + self * x1;
      qg0 = dg * qg0 + wg * x0;
      qg1 = dg * qg1 + wg * x1;
      qh0 = dh * qh0 + wh * x0;
      qh1 = dh * qh1 + wh * x1;
    }
    double* to = full ? y : pad;
    __builtin_memcpy(to, &r0, sizeof r0);
    __builtin_memcpy(to + 4, &r1, sizeof r1);
    if (!full)
      for (std::size_t b = 0; b < lanes; ++b) y[b] = pad[b];
  }
}

// Many lanes (a free-k fit has P + 1 ≈ n): row by row, the running sums in `q` (2 width, L1), the
// inner loop across all lanes of a row. The lanes' chains are independent, so their latency hides
// behind one another, and each row is read once, front to back, where the register groups would
// walk the whole array once per group of eight.
template <bool kSolve>
__attribute__((always_inline)) inline void two_term_rows(const TwoTerms& t, std::size_t n, const double* s, double self,
                                                         std::size_t width, const double* in, double* out,
                                                         double* __restrict q) {
  double* __restrict qg = q;
  double* __restrict qh = q + width;
  for (std::size_t b = 0; b < 2 * width; ++b) q[b] = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double og = t.og[i], oh = t.oh[i], dg = t.dg[i], dh = t.dh[i];
    const double* x = in + i * width;
    double* y = out + i * width;
    if constexpr (kSolve) {
      const double inv = 1.0 / (1.0 + s[i]), sv = s[i] * inv, ag = t.wg[i] * sv, ah = t.wh[i] * sv;
      for (std::size_t b = 0; b < width; ++b) {
        const double total = x[b] + og * qg[b] + oh * qh[b];
        y[b] = total * inv;
        qg[b] = dg * qg[b] + ag * total;
        qh[b] = dh * qh[b] + ah * total;
      }
    } else {
      const double wg = t.wg[i], wh = t.wh[i];
      for (std::size_t b = 0; b < width; ++b) {
        const double v = x[b];
        y[b] = og * qg[b] + oh * qh[b] + self * v;
        qg[b] = dg * qg[b] + wg * v;
        qh[b] = dh * qh[b] + wh * v;
      }
    }
  }
}

constexpr std::size_t kRowwiseWidth = 16;  // above this many lanes, row by row

template <bool kSolve>
__attribute__((always_inline)) inline void two_term_interleaved(const TwoTerms& t, std::size_t n, const double* s,
                                                                double self, std::size_t width, const double* in,
                                                                double* out, double* q) {
  if (width > kRowwiseWidth) {
    two_term_rows<kSolve>(t, n, s, self, width, in, out, q);
    return;
  }
  for (std::size_t first = 0; first < width; first += 8)
    two_term_group<kSolve>(t, n, s, self, width, width - first < 8 ? width - first : 8, in + first, out + first);
}

// AVX2 with FMA where the processor has both (target_clones takes one feature per clone, so the
// choice is made here, once), the portable build otherwise.
__attribute__((target("avx2,fma"))) void birth_interleaved_avx2(const TwoTerms& t, std::size_t n, double self,
                                                                std::size_t width, const double* v, double* out,
                                                                double* q) {
  two_term_interleaved<false>(t, n, nullptr, self, width, v, out, q);
}
__attribute__((target("avx2,fma"))) void solve_interleaved_avx2(const TwoTerms& t, std::size_t n, const double* s,
                                                                std::size_t width, const double* c, double* y,
                                                                double* q) {
  two_term_interleaved<true>(t, n, s, 0.0, width, c, y, q);
}
void birth_interleaved_portable(const TwoTerms& t, std::size_t n, double self, std::size_t width, const double* v,
                                double* out, double* q) {
  two_term_interleaved<false>(t, n, nullptr, self, width, v, out, q);
}
void solve_interleaved_portable(const TwoTerms& t, std::size_t n, const double* s, std::size_t width, const double* c,
                                double* y, double* q) {
  two_term_interleaved<true>(t, n, s, 0.0, width, c, y, q);
}
// MILLPBM_PORTABLE_KERNELS=1 forces the portable build, so that the tests run it on any machine.
bool have_avx2_fma() {
  static const bool yes = std::getenv("MILLPBM_PORTABLE_KERNELS") == nullptr && __builtin_cpu_supports("avx2") &&
                          __builtin_cpu_supports("fma");
  return yes;
}

}  // namespace

void BreakageDistribution::birth_interleaved(std::size_t width, const double* v, double* out, std::span<double> scratch,
                                             double self) const {
  if (scratch.size() < 2 * width) throw std::invalid_argument("birth_interleaved: scratch needs 2 width entries");
  if (terms_.size() == 2) {
    const TwoTerms t{terms_[0].decay.data(), terms_[0].one_minus_decay.data(), terms_[0].weight.data(),
                     terms_[1].decay.data(), terms_[1].one_minus_decay.data(), terms_[1].weight.data()};
    (have_avx2_fma() ? birth_interleaved_avx2 : birth_interleaved_portable)(t, n_, self, width, v, out,
                                                                            scratch.data());
    return;
  }
  // Tabulated b: row i reads rows j <= i of v only, so going from the finest row up keeps an
  // in-place call correct.
  if (!structured()) {
    for (std::size_t i = n_; i-- > 0;) {
      double* o = out + i * width;
      double* acc = scratch.data();
      for (std::size_t b = 0; b < width; ++b) acc[b] = self * v[i * width + b];
      for (std::size_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
        const double bij = value_[p];
        const double* x = v + column_[p] * width;
        for (std::size_t b = 0; b < width; ++b) acc[b] += bij * x[b];
      }
      std::copy(acc, acc + width, o);
    }
    return;
  }
  const PowerTerm& g = terms_[0];
  double* qg = scratch.data();
  std::fill(qg, qg + width, 0.0);
  for (std::size_t i = 0; i < n_; ++i)
    for (std::size_t b = 0; b < width; ++b) {
      const double x = v[i * width + b];
      out[i * width + b] = g.one_minus_decay[i] * qg[b] + self * x;
      qg[b] = g.decay[i] * qg[b] + g.weight[i] * x;
    }
}

void BreakageDistribution::solve_lower_interleaved(std::span<const double> s, std::size_t width, const double* c,
                                                   double* y, std::span<double> scratch) const {
  if (scratch.size() < 2 * width) throw std::invalid_argument("solve_lower_interleaved: scratch needs 2 width entries");
  if (terms_.size() == 2) {
    const TwoTerms t{terms_[0].decay.data(), terms_[0].one_minus_decay.data(), terms_[0].weight.data(),
                     terms_[1].decay.data(), terms_[1].one_minus_decay.data(), terms_[1].weight.data()};
    (have_avx2_fma() ? solve_interleaved_avx2 : solve_interleaved_portable)(t, n_, s.data(), width, c, y,
                                                                            scratch.data());
    return;
  }
  if (!structured()) {
    for (std::size_t i = 0; i < n_; ++i) {
      double* acc = scratch.data();
      std::copy(c + i * width, c + (i + 1) * width, acc);
      for (std::size_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
        const double f = value_[p] * s[column_[p]];
        const double* x = y + column_[p] * width;
        for (std::size_t b = 0; b < width; ++b) acc[b] += f * x[b];
      }
      const double inv = 1.0 / (1.0 + s[i]);
      for (std::size_t b = 0; b < width; ++b) y[i * width + b] = acc[b] * inv;
    }
    return;
  }
  const PowerTerm& g = terms_[0];
  double* qg = scratch.data();
  std::fill(qg, qg + width, 0.0);
  for (std::size_t i = 0; i < n_; ++i) {
    const double inv = 1.0 / (1.0 + s[i]), a = g.weight[i] * s[i] * inv;
    for (std::size_t b = 0; b < width; ++b) {
      const double total = c[i * width + b] + g.one_minus_decay[i] * qg[b];
      y[i * width + b] = total * inv;
      qg[b] = g.decay[i] * qg[b] + a * total;
    }
  }
}

void BreakageDistribution::solve_lower_from(std::size_t first, std::span<const double> s, std::span<const double> d,
                                            std::span<const double> c, std::span<double> y) const {
  if (!structured()) {
    for (std::size_t i = first; i < n_; ++i) {
      double sum = c[i];
      for (std::size_t p = row_start_[i]; p < row_start_[i + 1]; ++p) sum += value_[p] * s[column_[p]] * y[column_[p]];
      y[i] = sum / d[i];
    }
    return;
  }
  std::vector<double> q(terms_.size(), 0.0);
  for (std::size_t i = 0; i < n_; ++i) {
    if (i >= first) {
      double sum = c[i];
      for (std::size_t t = 0; t < terms_.size(); ++t) sum += terms_[t].one_minus_decay[i] * q[t];
      y[i] = sum / d[i];
    }
    const double v = s[i] * y[i];
    for (std::size_t t = 0; t < terms_.size(); ++t) q[t] = terms_[t].decay[i] * q[t] + terms_[t].weight[i] * v;
  }
}

}  // namespace millpbm
