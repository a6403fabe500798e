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

}  // namespace nvs::kernels
