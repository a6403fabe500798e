#pragma once
// The random numbers behind the procedural shapes. std's distributions are implementation-
// defined (libstdc++ and libc++ give different numbers), so the shapes draw from splitmix64
// and turn its bits into numbers here, the same way on every machine.
#include <cstdint>
#include <string_view>

namespace nvs::data {

class ShapeRng {
 public:
  explicit ShapeRng(uint64_t seed) : state_(seed) {}

  uint64_t next() {  // splitmix64 (Steele, Lea, Flood 2014)
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double unit() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1), 53 exact bits
  float uniform(float lo, float hi) { return lo + float(unit()) * (hi - lo); }
  bool chance(double p) { return unit() < p; }
  int pick(int n) { return int(next() % uint64_t(n)); }  // 0 .. n-1; the bias of % is ~n / 2^64
  int range(int lo, int hi) { return lo + pick(hi - lo + 1); }  // lo .. hi inclusive

 private:
  uint64_t state_;
};

// One stream per (category, index, seed): FNV-1a of the name, then each number mixed in through
// a splitmix64 step so that neighbouring indices and seeds give unrelated streams.
inline uint64_t shape_stream(std::string_view category, uint64_t index, uint64_t seed) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (char c : category) h = (h ^ uint8_t(c)) * 0x100000001b3ull;
  ShapeRng mix(h ^ index);
  uint64_t a = mix.next();
  ShapeRng mix2(a ^ seed * 0xd1b54a32d192ed03ull);
  return mix2.next();
}

}  // namespace nvs::data
