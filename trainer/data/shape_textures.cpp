#include "shape_textures.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace nvs::data {

namespace {

// Smoothly interpolated random values on a cells_x x cells_y lattice over the unit square.
class ValueNoise {
 public:
  ValueNoise(ShapeRng& rng, int cells_x, int cells_y) : nx_(cells_x + 1), ny_(cells_y + 1), values_(size_t(nx_ * ny_)) {
    for (float& v : values_) v = float(rng.unit());
  }
  float at(float x, float y) const {  // x, y in [0, 1]
    float fx = x * float(nx_ - 1), fy = y * float(ny_ - 1);
    int ix = std::min(int(fx), nx_ - 2), iy = std::min(int(fy), ny_ - 2);
    float tx = smooth(fx - float(ix)), ty = smooth(fy - float(iy));
    float a = value(ix, iy) + tx * (value(ix + 1, iy) - value(ix, iy));
    float b = value(ix, iy + 1) + tx * (value(ix + 1, iy + 1) - value(ix, iy + 1));
    return a + ty * (b - a);
  }

 private:
  static float smooth(float t) { return t * t * (3 - 2 * t); }
  float value(int x, int y) const { return values_[size_t(y * nx_ + x)]; }
  int nx_, ny_;
  std::vector<float> values_;
};

uint8_t to_byte(float c) { return uint8_t(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f)); }

}  // namespace

Image pattern_texture(ShapeRng& rng, Pattern pattern, glm::vec3 a, glm::vec3 b, int size) {
  Image image = make_image(size, size);
  // mix(x, y) in [0, 1]: how much of colour b the texel at (x, y) / size gets.
  std::vector<float> mix(size_t(size) * size);
  auto at = [&](int x, int y) -> float& { return mix[size_t(y) * size + x]; };
  if (pattern == Pattern::checker) {
    int cells = 2 << rng.pick(4);  // 2, 4, 8 or 16 squares a side
    int cell = std::max(1, size / cells);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) at(x, y) = float(((x / cell) + (y / cell)) & 1);
  } else if (pattern == Pattern::stripes) {
    int count = rng.range(2, 12), direction = rng.pick(3);  // across, along, diagonal
    float duty = rng.uniform(0.3f, 0.7f);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        float s = direction == 0 ? float(x) : direction == 1 ? float(y) : 0.5f * float(x + y);
        float t = s * float(count) / float(size);
        at(x, y) = t - std::floor(t) < duty ? 1.0f : 0.0f;
      }
  } else if (pattern == Pattern::noise) {
    // One draw per statement: the order in which function arguments are evaluated is unspecified.
    int coarse_x = rng.range(2, 5), coarse_y = rng.range(2, 5), fine_x = rng.range(8, 14), fine_y = rng.range(8, 14);
    ValueNoise coarse(rng, coarse_x, coarse_y), fine(rng, fine_x, fine_y);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        float u = float(x) / float(size - 1), v = float(y) / float(size - 1);
        at(x, y) = 0.65f * coarse.at(u, v) + 0.35f * fine.at(u, v);
      }
  } else {  // wood grain: rings along one axis, bent by stretched noise
    bool vertical = rng.chance(0.5);
    float rings = rng.uniform(4.0f, 12.0f), bend = rng.uniform(0.5f, 2.0f);
    int warp_cells = rng.range(6, 12);
    ValueNoise warp(rng, 2, warp_cells);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        float u = float(vertical ? x : y) / float(size - 1), v = float(vertical ? y : x) / float(size - 1);
        float s = std::sin(2.0f * std::numbers::pi_v<float> * (rings * u + bend * warp.at(v, u)));
        at(x, y) = std::pow(0.5f + 0.5f * s, 3.0f);
      }
  }
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      glm::vec3 c = a + at(x, y) * (b - a);
      uint8_t* p = image.pixel(x, y);
      p[0] = to_byte(c.r), p[1] = to_byte(c.g), p[2] = to_byte(c.b), p[3] = 255;
    }
  return image;
}

}  // namespace nvs::data
