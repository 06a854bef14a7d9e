// A small, fully specified random number generator (SplitMix64 seeding a
// xoshiro256**), so the same seed gives the same bytes on every platform and
// standard library; std::uniform_*_distribution make no such promise.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string_view>

namespace law::core {

// The one way to make a random stream: every stream of a run is seeded by
// (run seed, purpose, indices), e.g. DeriveSeed(seed, "episode-order", {iteration,
// actor}), so a stream never depends on what happened before it (a resumed run
// draws what the uninterrupted run drew) and two purposes never share a stream.
uint64_t DeriveSeed(uint64_t seed, std::string_view purpose, std::initializer_list<uint64_t> indices = {});

// 64 bits from the operating system's entropy source (std::random_device), never 0:
// a run's identity, distinct between two runs started with the same seed.
uint64_t RandomId();

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (auto& s : s_) s = SplitMix(x);
  }

  uint64_t NextU64() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive); hi >= lo.
  int64_t UniformInt(int64_t lo, int64_t hi) {
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
    return lo + static_cast<int64_t>(NextU64() % span);
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  // A child generator for an independent stream (e.g. per room).
  Rng Fork() { return Rng(NextU64()); }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t SplitMix(uint64_t& x) {
    uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  uint64_t s_[4];
  friend uint64_t DeriveSeed(uint64_t, std::string_view, std::initializer_list<uint64_t>);
};

}  // namespace law::core
