// The random stream of the breakage (issue 9): xoshiro256** (Blackman & Vigna 2018), seeded with
// splitmix64. Its whole state is four integers, so a checkpoint stores it raw and a restarted run
// draws the very numbers the uninterrupted one would.
#pragma once

#include <array>
#include <cstdint>

namespace millpbm::dem {

class BreakageRng {
 public:
  explicit BreakageRng(std::uint64_t seed = 1) {
    // splitmix64 spreads any seed (0 included) over the four words.
    for (auto& w : state_) {
      seed += 0x9e3779b97f4a7c15ULL;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      w = z ^ (z >> 31);
    }
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // Raw state, for checkpoints.
  std::array<std::uint64_t, 4>& state() { return state_; }
  const std::array<std::uint64_t, 4>& state() const { return state_; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> state_{};
};

}  // namespace millpbm::dem
