// Tabulated selection functions: constant per class, and piecewise linear in time.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "src/pbm/selection.h"

namespace millpbm {
namespace {

// Accepts n rates (pan's must be 0) or n-1 (pan implied); checks finiteness and sign.
std::vector<double> checked_rates(const SizeGrid& grid, std::vector<double> rate, const std::string& what) {
  const std::size_t n = grid.size();
  if (rate.size() + 1 == n) rate.push_back(0.0);
  if (rate.size() != n)
    throw std::invalid_argument(what + " has " + std::to_string(rate.size()) + " values; expected " +
                                std::to_string(n) + " (one per class) or " + std::to_string(n - 1) +
                                " (the pan's 0 left out)");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(rate[i]) || rate[i] < 0.0)
      throw std::invalid_argument(what + " value " + std::to_string(i + 1) + " must be finite and >= 0");
  if (rate[n - 1] != 0.0) throw std::invalid_argument(what + ": the pan (class " + std::to_string(n) + ") cannot break; its rate must be 0");
  return rate;
}

class TableSelection final : public SelectionFunction {
 public:
  TableSelection(const SizeGrid& grid, std::vector<double> rate) : rate_(checked_rates(grid, std::move(rate), "rate table")) {}
  std::string name() const override { return "table"; }
  void rates_per_s(double, std::span<double> out) const override { std::copy(rate_.begin(), rate_.end(), out.begin()); }

 private:
  std::vector<double> rate_;
};

class TimeTableSelection final : public SelectionFunction {
 public:
  TimeTableSelection(const SizeGrid& grid, std::vector<double> times_s, std::vector<std::vector<double>> rows)
      : times_s_(std::move(times_s)) {
    if (times_s_.empty()) throw std::invalid_argument("time table needs at least one time");
    if (rows.size() != times_s_.size())
      throw std::invalid_argument("time table has " + std::to_string(times_s_.size()) + " times but " +
                                  std::to_string(rows.size()) + " rows of rates");
    for (std::size_t r = 0; r < times_s_.size(); ++r) {
      if (!std::isfinite(times_s_[r])) throw std::invalid_argument("time table: time " + std::to_string(r + 1) + " is not finite");
      if (r > 0 && !(times_s_[r] > times_s_[r - 1]))
        throw std::invalid_argument("time table: times must increase strictly (row " + std::to_string(r + 1) + ")");
      rows_.push_back(checked_rates(grid, std::move(rows[r]), "time table row " + std::to_string(r + 1)));
    }
  }
  std::string name() const override { return "time-table"; }
  bool time_variant() const override { return times_s_.size() > 1; }
  void rates_per_s(double t, std::span<double> out) const override {
    if (t <= times_s_.front()) return copy_row(0, out);
    if (t >= times_s_.back()) return copy_row(times_s_.size() - 1, out);
    const std::size_t hi = std::upper_bound(times_s_.begin(), times_s_.end(), t) - times_s_.begin();
    const std::size_t lo = hi - 1;
    const double w = (t - times_s_[lo]) / (times_s_[hi] - times_s_[lo]);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = (1.0 - w) * rows_[lo][i] + w * rows_[hi][i];
  }

 private:
  void copy_row(std::size_t r, std::span<double> out) const { std::copy(rows_[r].begin(), rows_[r].end(), out.begin()); }
  std::vector<double> times_s_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace

std::unique_ptr<SelectionFunction> make_table_selection(const SizeGrid& grid, std::vector<double> rate_per_s) {
  return std::make_unique<TableSelection>(grid, std::move(rate_per_s));
}

std::unique_ptr<SelectionFunction> make_time_table_selection(const SizeGrid& grid, std::vector<double> times_s,
                                                             std::vector<std::vector<double>> rate_per_s) {
  return std::make_unique<TimeTableSelection>(grid, std::move(times_s), std::move(rate_per_s));
}

}  // namespace millpbm
