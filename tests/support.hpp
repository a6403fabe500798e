#pragma once
// Shared by the tests: one device context per test process (validation on, from CTest's
// environment), random data, and closeness checks against CPU references.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "engine/context.hpp"
#include "engine/instance.hpp"

namespace nvs::test {

Context& context();

inline std::vector<float> random_values(size_t n, uint32_t seed, float lo = -1, float hi = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

// max |got - want| / max(1, max |want|): one figure for a whole tensor.
inline double max_scaled_error(const std::vector<float>& got, const std::vector<float>& want) {
  REQUIRE(got.size() == want.size());
  double scale = 1, err = 0;
  for (float w : want) scale = std::max(scale, double(std::fabs(w)));
  for (size_t i = 0; i < got.size(); ++i) err = std::max(err, std::fabs(double(got[i]) - double(want[i])));
  return err / scale;
}

}  // namespace nvs::test
