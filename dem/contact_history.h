// What a contact remembers from one step to the next: the tangential spring, last step's force
// (for the trapezoid rule of the energy balance), the open impact event and whether the pair
// overlaps. One layout for both families of contacts: particle pairs (indexed by the pair's
// place in the neighbour list) and wall slots (indexed by 4 i + slot).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace millpbm::dem {

struct ContactHistory {
  std::vector<double> shear;          // 3 per contact: accumulated tangential displacement [m]
  std::vector<double> fprev;          // 6 per contact: last step's force [N] and rolling torque [N m] on i
  std::vector<std::int32_t> event;    // open impact event in the ContactLedger, -1 for none
  std::vector<std::uint8_t> contact;  // 1 while the overlap is positive

  std::size_t size() const { return contact.size(); }

  // `n` contacts, none touching.
  void assign(std::size_t n) {
    shear.assign(3 * n, 0.0);
    fprev.assign(6 * n, 0.0);
    event.assign(n, -1);
    contact.assign(n, 0);
  }

  // Contact k starts touching: true on the first step of a new contact.
  bool touch(std::size_t k) {
    if (contact[k]) return false;
    contact[k] = 1;
    return true;
  }

  // Contact k stopped touching: the spring and the last force are cleared; returns the impact
  // event that was open on it (-1 for none), which the caller hands to the ledger to close.
  std::int32_t release(std::size_t k) {
    double* fp = &fprev[6 * k];
    fp[0] = fp[1] = fp[2] = fp[3] = fp[4] = fp[5] = 0.0;
    contact[k] = 0;
    shear[3 * k] = shear[3 * k + 1] = shear[3 * k + 2] = 0.0;
    const std::int32_t e = event[k];
    event[k] = -1;
    return e;
  }

  // Copies contact `from` of `old` into contact `to` (the neighbour list's merge on rebuild).
  void copy_from(const ContactHistory& old, std::size_t from, std::size_t to) {
    for (int q = 0; q < 3; ++q) shear[3 * to + q] = old.shear[3 * from + q];
    for (int q = 0; q < 6; ++q) fprev[6 * to + q] = old.fprev[6 * from + q];
    event[to] = old.event[from];
    contact[to] = old.contact[from];
  }

  std::size_t memory_bytes() const {
    return shear.capacity() * sizeof(double) + fprev.capacity() * sizeof(double) +
           event.capacity() * sizeof(std::int32_t) + contact.capacity();
  }
};

}  // namespace millpbm::dem
