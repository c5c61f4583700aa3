// Neighbours: a half Verlet list (j > i, each row sorted, CSR form) built from linked cells of
// size d_max + skin over the particles' bounding box, with the contact history of every listed
// pair. The history travels across rebuilds by merging the sorted rows, so a contact keeps its
// tangential spring and its impact event when the list is rebuilt under it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "dem/contact_history.h"

namespace millpbm::dem {

class NeighbourList {
 public:
  // Lists every pair closer than r_i + r_j + skin_m (surface gap below the skin) among the n
  // particles, keeping the history of the pairs that were listed before, and splits the rows
  // into `threads` ranges of about equal pair count. `cell_size_m` >= d_max + skin.
  void rebuild(const double* x_m, const double* y_m, const double* z_m, const double* radius_m, std::size_t n,
               double skin_m, double cell_size_m, int threads);

  // Row i: pairs start[i] ... start[i + 1] - 1, partner j[p] > i. Empty before the first rebuild.
  std::vector<std::uint32_t> start, j;
  // One entry per pair p.
  ContactHistory history;
  // Rows of thread t: row_begin[t] ... row_begin[t + 1] - 1, balanced by pair count.
  std::vector<std::size_t> row_begin;

  std::size_t pairs() const { return j.size(); }
  // Bytes of the list, its history and the cells.
  std::size_t memory_bytes() const;

 private:
  // Linked cells, kept between rebuilds so that their memory is reused.
  std::vector<std::uint32_t> cell_start_, cell_particles_;
  int cells_x_ = 0, cells_y_ = 0, cells_z_ = 0;
};

}  // namespace millpbm::dem
