#include "src/spectra/impact_summary.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace millpbm::dem {

void LogMoments::add(double v, double energy) {
  if (!(v > 0.0) || !std::isfinite(v)) {  // zero energy (or a NaN from a foreign table, refused upstream)
    ++non_positive;
    return;
  }
  const auto bin = static_cast<std::int32_t>(std::floor(kBinsPerDecade * std::log10(v)));
  const std::int32_t n = static_cast<std::int32_t>(count.size());
  if (n == 0) {
    first_bin = bin;
  } else if (bin < first_bin) {  // grow downwards: shift the occupied range up
    const auto grow = static_cast<std::size_t>(first_bin - bin);
    count.insert(count.begin(), grow, 0);
    sum_v.insert(sum_v.begin(), grow, 0.0);
    sum_energy.insert(sum_energy.begin(), grow, 0.0);
    min_v.insert(min_v.begin(), grow, std::numeric_limits<double>::infinity());
    max_v.insert(max_v.begin(), grow, 0.0);
    first_bin = bin;
  }
  const auto k = static_cast<std::size_t>(bin - first_bin);
  if (k >= count.size()) {
    count.resize(k + 1, 0);
    sum_v.resize(k + 1, 0.0);
    sum_energy.resize(k + 1, 0.0);
    min_v.resize(k + 1, std::numeric_limits<double>::infinity());
    max_v.resize(k + 1, 0.0);
  }
  ++count[k];
  sum_v[k] += v;
  sum_energy[k] += energy;
  min_v[k] = std::min(min_v[k], v);
  max_v[k] = std::max(max_v[k], v);
}

std::int64_t LogMoments::impacts() const {
  std::int64_t n = non_positive;
  for (const std::int64_t c : count) n += c;
  return n;
}

std::size_t LogMoments::memory_bytes() const {
  return count.capacity() * sizeof(std::int64_t) +
         (sum_v.capacity() + sum_energy.capacity() + min_v.capacity() + max_v.capacity()) * sizeof(double);
}

}  // namespace millpbm::dem
