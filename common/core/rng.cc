#include "common/core/rng.h"

#include <random>

namespace law::core {

uint64_t DeriveSeed(uint64_t seed, std::string_view purpose, std::initializer_list<uint64_t> indices) {
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a of the purpose
  for (char c : purpose) h = (h ^ static_cast<uint8_t>(c)) * 0x100000001b3ULL;
  uint64_t x = seed ^ Rng::SplitMix(h);
  uint64_t out = Rng::SplitMix(x);
  for (uint64_t i : indices) {
    x = out ^ i;
    out = Rng::SplitMix(x);
  }
  return out;
}

uint64_t RandomId() {
  std::random_device rd;
  for (;;) {
    const uint64_t id = (static_cast<uint64_t>(rd()) << 32) ^ rd();
    if (id != 0) return id;
  }
}

}  // namespace law::core
