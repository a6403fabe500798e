#pragma once
// The random numbers behind the procedural shapes: seeded_random.hpp's stream (the same on
// every machine, unlike std's distributions), with the draws the generators read best with.
#include <cstdint>
#include <string_view>

#include "seeded_random.hpp"

namespace nvs::data {

class ShapeRng : public SeededRandom {
 public:
  using SeededRandom::SeededRandom;
  double unit() { return SeededRandom::uniform(); }  // [0, 1)
  float uniform(float lo, float hi) { return lo + float(unit()) * (hi - lo); }
  bool chance(double p) { return unit() < p; }
  int pick(int n) { return int(below(uint64_t(n))); }          // 0 .. n-1
  int range(int lo, int hi) { return lo + pick(hi - lo + 1); }  // lo .. hi inclusive
};

// One stream per (category, index, seed): FNV-1a of the name, then the index and the seed each
// mixed in through a splitmix64 step, so that neighbouring indices and seeds give unrelated
// streams. (The test of the shapes' variety was calibrated on exactly these streams.)
inline uint64_t shape_stream(std::string_view category, uint64_t index, uint64_t seed) {
  const uint64_t a = mix64((fnv1a(category) ^ index) + 0x9e3779b97f4a7c15ull);
  return mix64((a ^ seed * 0xd1b54a32d192ed03ull) + 0x9e3779b97f4a7c15ull);
}

}  // namespace nvs::data
