#include "dem/neighbour_list.h"

#include <algorithm>
#include <cmath>

namespace millpbm::dem {

void NeighbourList::rebuild(const double* x_m, const double* y_m, const double* z_m, const double* radius_m,
                            std::size_t n, double skin_m, double cell_size_m, int threads) {
  // Cells cover the particles' bounding box (not the drum: a test may use a huge, locally flat
  // drum), with at most about 2 cells per particle so that memory stays bounded.
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t i = 0; i < n; ++i) {
    lo[0] = std::min(lo[0], x_m[i]);
    hi[0] = std::max(hi[0], x_m[i]);
    lo[1] = std::min(lo[1], y_m[i]);
    hi[1] = std::max(hi[1], y_m[i]);
    lo[2] = std::min(lo[2], z_m[i]);
    hi[2] = std::max(hi[2], z_m[i]);
  }
  if (n == 0) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0.0;
  double h = cell_size_m;
  auto count_cells = [&](double hh, int* nc) {
    double total = 1.0;
    for (int d = 0; d < 3; ++d) {
      nc[d] = std::max(1, static_cast<int>(std::floor((hi[d] - lo[d]) / hh)) + 1);
      total *= nc[d];
    }
    return total;
  };
  int nc3[3];
  while (count_cells(h, nc3) > 2.0 * static_cast<double>(n) + 64.0) h *= 1.25;
  cells_x_ = nc3[0];
  cells_y_ = nc3[1];
  cells_z_ = nc3[2];
  auto cell_coord = [&](double v, double l, int ncell_d) {
    const int c = static_cast<int>(std::floor((v - l) / h));
    return std::clamp(c, 0, ncell_d - 1);
  };
  const std::size_t ncell = static_cast<std::size_t>(cells_x_) * cells_y_ * cells_z_;
  cell_start_.assign(ncell + 1, 0);
  cell_particles_.resize(n);
  std::vector<std::uint32_t> cell_of(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cell_coord(x_m[i], lo[0], cells_x_), cy = cell_coord(y_m[i], lo[1], cells_y_),
              cz = cell_coord(z_m[i], lo[2], cells_z_);
    cell_of[i] = static_cast<std::uint32_t>((cz * cells_y_ + cy) * cells_x_ + cx);
    ++cell_start_[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_particles_[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }
  std::vector<std::uint32_t> new_start(n + 1, 0), new_j;
  new_j.reserve(j.size() + 16);
  std::vector<std::uint32_t> row;
  for (std::size_t i = 0; i < n; ++i) {
    row.clear();
    const int c = static_cast<int>(cell_of[i]);
    const int cx = c % cells_x_, cy = (c / cells_x_) % cells_y_, cz = c / (cells_x_ * cells_y_);
    for (int dz = -1; dz <= 1; ++dz) {
      const int zc = cz + dz;
      if (zc < 0 || zc >= cells_z_) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int yc = cy + dy;
        if (yc < 0 || yc >= cells_y_) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xc = cx + dx;
          if (xc < 0 || xc >= cells_x_) continue;
          const std::size_t cc = (static_cast<std::size_t>(zc) * static_cast<std::size_t>(cells_y_) + static_cast<std::size_t>(yc)) * static_cast<std::size_t>(cells_x_) + static_cast<std::size_t>(xc);
          for (std::uint32_t q = cell_start_[cc]; q < cell_start_[cc + 1]; ++q) {
            const std::uint32_t k = cell_particles_[q];
            if (k <= i) continue;
            const double ddx = x_m[i] - x_m[k], ddy = y_m[i] - y_m[k], ddz = z_m[i] - z_m[k];
            const double cut = radius_m[i] + radius_m[k] + skin_m;
            if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) row.push_back(k);
          }
        }
      }
    }
    std::sort(row.begin(), row.end());
    new_j.insert(new_j.end(), row.begin(), row.end());
    new_start[i + 1] = static_cast<std::uint32_t>(new_j.size());
  }
  // Carry the contact history over: both rows are sorted, so a merge finds the surviving pairs.
  const std::size_t np = new_j.size();
  ContactHistory new_history;
  new_history.assign(np);
  if (!start.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t a = start[i], ae = start[i + 1], b = new_start[i], be = new_start[i + 1];
      while (a < ae && b < be) {
        if (j[a] < new_j[b]) {
          ++a;
        } else if (new_j[b] < j[a]) {
          ++b;
        } else {
          new_history.copy_from(history, a, b);
          ++a;
          ++b;
        }
      }
    }
  }
  start.swap(new_start);
  j.swap(new_j);
  std::swap(history, new_history);
  // Rows per thread, balanced by pair count (plus one unit per row for the row overhead).
  const auto nthreads = static_cast<std::size_t>(std::max(1, threads));
  row_begin.assign(nthreads + 1, n);
  row_begin[0] = 0;
  const double total = static_cast<double>(np + n);
  std::size_t t = 1;
  for (std::size_t i = 0; i < n && t < nthreads; ++i) {
    const double done = static_cast<double>(start[i] + i);
    if (done >= total * static_cast<double>(t) / static_cast<double>(nthreads)) row_begin[t++] = i;
  }
  for (; t < nthreads; ++t) row_begin[t] = n;
}

std::size_t NeighbourList::memory_bytes() const {
  auto b = [](const auto& v) { return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type); };
  return b(start) + b(j) + history.memory_bytes() + b(cell_start_) + b(cell_particles_);
}

}  // namespace millpbm::dem
