// Breakage distributions b_ij of docs/science.md §3–4 (row i receives from column j, j < i), kept in
// the form that makes the birth term and the implicit solve O(n) (docs/science.md §9):
//  - structured: B_ij = Σ_t w_t(j) (x_i / x_{j+1})^{e_t}, a sum of separable power laws (Austin,
//    Vogel), evaluated with running sums; never stored as a matrix;
//  - tabulated: a strictly lower-triangular sparse matrix (CSR), still solved by forward substitution.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "src/common/size_grid.h"

namespace millpbm {

// Austin cumulative breakage function, docs/science.md §4:
// B_ij = Φ_j (x_i/x_{j+1})^γ + (1 − Φ_j)(x_i/x_{j+1})^β,  Φ_j = Φ (x̄_j / 1 mm)^(−δ).
struct AustinBreakageParams {
  double phi = 0.5;
  double gamma = 1.0;
  double beta = 4.0;
  double delta = 0.0;
};

// The Austin B of one entry, written once with its derivatives (the fit's sensitivities and the
// registry's derivative call these; BreakageDistribution::austin builds its columns from the
// same column weight): B_ij = Φ_j ρ^γ + (1 − Φ_j) ρ^β, ρ = x_i/x_{j+1}, Φ_j = Φ (x̄_j/1 mm)^−δ.
struct AustinColumnWeight {
  double value = 0.0, d_phi = 0.0, d_delta = 0.0;  // Φ_j, ∂Φ_j/∂Φ, ∂Φ_j/∂δ
};
// δ = 0 exactly gives Φ_j = Φ exactly (no rounding through the power).
AustinColumnWeight austin_column_weight(double representative_m, double phi, double delta);
struct AustinCumulative {
  double value = 0.0, d_phi = 0.0, d_gamma = 0.0, d_beta = 0.0, d_delta = 0.0;
};
// rho = x_i/x_{j+1} in (0, 1], representative_m = x̄_j of the parent class.
AustinCumulative austin_cumulative(double rho, double representative_m, const AustinBreakageParams& p);

class BreakageDistribution {
 public:
  // Throws std::invalid_argument when γ, β are not positive or some b_ij < 0 (B not monotone; the
  // message names the classes), which is an error, not something to clip. A Φ_j outside [0, 1]
  // (δ ≠ 0) whose b_ij all stay >= 0 is accepted with a warning (warnings()).
  static BreakageDistribution austin(const SizeGrid& grid, const AustinBreakageParams& p);
  // Vogel-type fragment distribution B_ij = (x_i / x_{j+1})^q (Vogel & Peukert 2003): the tanh factor
  // of their Q3 depends on the parent size only, so in the convention of docs/science.md §4 (everything
  // broken leaves the class) it is part of k_j, not of b; see src/pbm/README.md.
  static BreakageDistribution vogel(const SizeGrid& grid, double exponent_q);
  // Tabulated b (n×n, row i receives from column j). Checks: entries finite and >= 0, zero on and
  // above the diagonal, each breaking column sums to 1 within 1e-12; throws std::invalid_argument
  // naming the row and column otherwise. The pan's column must be all zero.
  static BreakageDistribution tabulated(const SizeGrid& grid, const std::vector<std::vector<double>>& b);

  std::size_t size() const { return n_; }
  // Doubts about the parameters that do not make B invalid (Φ_j outside [0, 1] with every b_ij >= 0),
  // one sentence each, for the command to print.
  const std::vector<std::string>& warnings() const { return warnings_; }
  bool structured() const { return !terms_.empty(); }

  // b_ij for one entry (O(i − j) for the structured form; for tests, output and assembly).
  double b(std::size_t i, std::size_t j) const;
  // Column j of b (b_ij for every i; zero for i <= j) in O(n): for assembling a matrix.
  void column(std::size_t j, std::span<double> out) const;
  // Cumulative B_ij = Σ_{l>=i} b_lj.
  double cumulative(std::size_t i, std::size_t j) const;

  // birth_i = Σ_{j<i} b_ij v_j, O(n) structured, O(nnz) tabulated.
  void birth(std::span<const double> v, std::span<double> birth) const;
  // Solves y_i (1 + s_i) − Σ_{j<i} b_ij s_j y_j = c_i for y, coarsest first: the implicit step
  // (I − h κ A) y = c with s = h κ k. y may alias c.
  void solve_lower(std::span<const double> s, std::span<const double> c, std::span<double> y) const;
  // The same two operations on `width` vectors stored interleaved, entry i of vector b at
  // [i·width + b] (the layout of the fit's augmented sensitivity system): the running sums of
  // different vectors are independent, so the inner loop runs across the vectors (vectorised) and
  // no recurrence waits on another. The birth adds self·v (self = −1: (B − I) v, the rate
  // operator's part). `scratch`: 2·width entries. out and y may alias v and c.
  void birth_interleaved(std::size_t width, const double* v, double* out, std::span<double> scratch,
                         double self = 0.0) const;
  void solve_lower_interleaved(std::span<const double> s, std::size_t width, const double* c, double* y,
                               std::span<double> scratch) const;
  // The general forward substitution y_i d_i − Σ_{j<i} b_ij s_j y_j = c_i for i >= first, with the
  // y_j of the classes before `first` taken as given. Reid's coefficients use it column by column.
  void solve_lower_from(std::size_t first, std::span<const double> s, std::span<const double> d,
                        std::span<const double> c, std::span<double> y) const;

 private:
  struct PowerTerm {
    std::vector<double> decay;            // rho_i^e  (0 for the pan)
    std::vector<double> one_minus_decay;  // 1 − rho_i^e, taken as the exact complement of decay
    std::vector<double> weight;           // w(j), the share of column j's mass in this term
  };
  BreakageDistribution() = default;
  std::size_t n_ = 0;
  std::vector<PowerTerm> terms_;
  std::vector<std::string> warnings_;
  // Tabulated form: CSR of the strict lower triangle.
  std::vector<std::size_t> row_start_;
  std::vector<std::size_t> column_;
  std::vector<double> value_;
};

}  // namespace millpbm
