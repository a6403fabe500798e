#pragma once
// A small deterministic random stream (splitmix64) and a seed mixer, so that shuffles and
// augmentations give the same numbers on every platform and whichever thread draws them
// (std:: distributions are implementation-defined).
#include <cmath>
#include <cstdint>
#include <string_view>
#include <initializer_list>

namespace nvs::data {

// The splitmix64 finaliser: a bijection on 64 bits that spreads every input bit over the output.
constexpr uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// FNV-1a over the bytes of s (64 bits): names into numbers; mix64 it before using its bits, as
// FNV alone leaves names that differ in their last character close together in the high bits.
constexpr uint64_t fnv1a(std::string_view s, uint64_t h = 0xcbf29ce484222325ull) {
  for (char c : s) h = (h ^ uint8_t(c)) * 0x100000001b3ull;
  return h;
}

// One seed from several values (seed, epoch, object, view ...); order matters.
constexpr uint64_t mix_seed(std::initializer_list<uint64_t> parts) {
  uint64_t h = 0x6a09e667f3bcc909ull;
  for (uint64_t p : parts) h = mix64(h ^ mix64(p + 0x9e3779b97f4a7c15ull));
  return h;
}

class SeededRandom {
 public:
  explicit SeededRandom(uint64_t seed) : state_(seed) {}

  uint64_t next_u64() {
    state_ += 0x9e3779b97f4a7c15ull;
    return mix64(state_);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return double(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform in [0, n) for n > 0, without modulo bias (rejects the top partial range).
  uint64_t below(uint64_t n) {
    uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t x;
    do x = next_u64();
    while (x >= limit);
    return x % n;
  }
  // Standard normal by Box-Muller (the cosine half; one value per call keeps the stream simple).
  double normal() {
    double u1 = 1.0 - uniform();  // (0, 1]: log stays finite
    double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace nvs::data
