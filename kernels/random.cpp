#include "random.hpp"

#include <cmath>

#include "dispatch.hpp"

namespace nvs::kernels {

std::array<uint32_t, 4> philox4x32(std::array<uint32_t, 4> c, std::array<uint32_t, 2> k) {
  for (int r = 0; r < 10; ++r) {
    const uint64_t p0 = uint64_t(0xD2511F53u) * c[0], p1 = uint64_t(0xCD9E8D57u) * c[2];
    c = {uint32_t(p1 >> 32) ^ c[1] ^ k[0], uint32_t(p1), uint32_t(p0 >> 32) ^ c[3] ^ k[1], uint32_t(p0)};
    k = {k[0] + 0x9E3779B9u, k[1] + 0xBB67AE85u};
  }
  return c;
}

static void random_fill(Recorder& rec, const Tensor& t, uint64_t seed, uint32_t stream, int dist, float a, float b) {
  if (!t.defined()) fail("random", "undefined tensor");
  Context& ctx = rec.context();
  AlignedArg o = aligned_arg(t, Access::Write);
  struct {
    int32_t n;
    uint32_t seed_lo, seed_hi, stream;
    float a, b;
    int32_t o_off;
  } p{int32_t(t.numel()), uint32_t(seed), uint32_t(seed >> 32), stream, a, b, int32_t(o.offset)};
  const bool v4 = vec4_fits(t.numel(), {o});
  constexpr uint32_t kLocal = 256;
  auto grid = grid_1d(ctx, uint64_t((t.numel() + 3) / 4), kLocal);  // a Philox block of four elements per invocation
  rec.dispatch(pipeline(ctx, "random", std::string(dist == 0 ? "random_uniform" : "random_normal") + (v4 ? "_vec4" : ""),
                        {BindingKind::Storage}, {kLocal, uint32_t(dist), v4 ? 1u : 0u}, sizeof p),
               {o.arg}, p, grid.x, grid.y);
}

void random_uniform(Recorder& rec, const Tensor& t, uint64_t seed, uint32_t stream, float lo, float hi) {
  if (!(hi > lo)) fail("random_uniform", "empty range");
  random_fill(rec, t, seed, stream, 0, lo, hi);
}
void random_normal(Recorder& rec, const Tensor& t, uint64_t seed, uint32_t stream, float mean, float stddev) {
  if (!(stddev >= 0)) fail("random_normal", "negative standard deviation");
  random_fill(rec, t, seed, stream, 1, mean, stddev);
}
void kaiming_normal(Recorder& rec, const Tensor& w, int64_t fan_in, uint64_t seed, uint32_t stream) {
  if (fan_in < 1) fail("kaiming_normal", "fan_in must be positive");
  random_normal(rec, w, seed, stream, 0.0f, float(std::sqrt(2.0 / double(fan_in))));
}

void random_fill_reference(std::vector<float>& out, uint64_t seed, uint32_t stream, bool normal, float a, float b) {
  const auto u01 = [](uint32_t bits) { return (float(bits >> 8) + 1.0f) * (1.0f / 16777216.0f); };  // in (0, 1]
  for (size_t q = 0; 4 * q < out.size(); ++q) {
    const auto r = philox4x32({uint32_t(q), stream, 0, 0}, {uint32_t(seed), uint32_t(seed >> 32)});
    float v[4];
    for (int w = 0; w < 4; ++w) v[w] = a + (b - a) * (u01(r[size_t(w)]) - 1.0f / 16777216.0f);
    if (normal)
      for (int j = 0; j < 2; ++j) {
        const float radius = std::sqrt(-2.0f * std::log(u01(r[size_t(2 * j)]))), angle = 6.283185307179586f * u01(r[size_t(2 * j + 1)]);
        v[2 * j] = a + b * radius * std::cos(angle);
        v[2 * j + 1] = a + b * radius * std::sin(angle);
      }
    for (size_t w = 0; w < 4 && 4 * q + w < out.size(); ++w) out[4 * q + w] = v[w];
  }
}

}  // namespace nvs::kernels
