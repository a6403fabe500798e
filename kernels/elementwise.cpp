#include "elementwise.hpp"

#include <algorithm>
#include <bit>

#include "dispatch.hpp"

namespace nvs::kernels {

static constexpr uint32_t kLocal = 256;

static void same_numel(const char* op, const Tensor& a, const Tensor& b) {
  if (!a.defined() || !b.defined()) fail(op, "undefined tensor");
  if (a.numel() != b.numel()) fail(op, "shapes " + shape_string(a.shape()) + " and " + shape_string(b.shape()) + " differ in size");
}

void fill(Recorder& rec, const Tensor& dst, float value) {
  if (!dst.defined()) fail("fill", "undefined tensor");
  rec.fill(dst.range(), std::bit_cast<uint32_t>(value));  // a transfer: memset on CPU devices
}

void copy2d(Recorder& rec, const Tensor& src, const Tensor& dst, const Block2d& b) {
  auto need = [](const Block2d& x, bool is_src) {
    uint64_t rows = is_src ? x.src_rows : x.rows, cols = is_src ? x.src_cols : x.cols;
    uint64_t ld = is_src ? x.src_ld : x.dst_ld, off = is_src ? x.src_off : x.dst_off;
    return rows == 0 ? 0 : (rows - 1) * ld + off + cols;
  };
  if (b.src_rows > b.rows || b.src_cols > b.cols || b.cols > b.dst_ld || b.src_cols > b.src_ld)
    fail("copy2d", "block does not fit its row lengths");
  if (need(b, true) > uint64_t(src.numel()) || need(b, false) > uint64_t(dst.numel()))
    fail("copy2d", "block reaches past a tensor (" + shape_string(src.shape()) + " -> " + shape_string(dst.shape()) + ")");
  Context& ctx = rec.context();
  AlignedArg s = aligned_arg(src, Access::Read), d = aligned_arg(dst, Access::Write), ts = texel_arg(src);
  const bool v4 = vec4_fits(0, {ts, d}) && (b.cols | b.src_cols | b.src_ld | b.dst_ld | b.src_off | b.dst_off) % 4 == 0;
  const uint32_t w = v4 ? 4 : 1;
  struct {
    FastDivisor div_cols;
    Block2d b;
  } push{fast_divisor(std::max<uint32_t>(b.cols / w, 1)),
         {b.rows, b.cols / w, b.src_rows, b.src_cols / w, b.src_ld / w, b.dst_ld / w, (b.src_off + (v4 ? ts.offset : s.offset)) / w,
          (b.dst_off + d.offset) / w, b.pad}};
  if (uint64_t(b.rows) * push.b.cols >= (uint64_t(1) << 31)) fail("copy2d", "block too large for 32-bit indexing");
  auto g = grid_1d(ctx, uint64_t(b.rows) * push.b.cols, kLocal);
  rec.dispatch(pipeline(ctx, "copy2d", v4 ? "copy2d_vec4" : "copy2d", {BindingKind::Storage, BindingKind::Storage, BindingKind::Texel},
                        {kLocal, v4 ? 1u : 0u}, sizeof push),
               {s.arg, d.arg, ts.arg}, push, g.x, g.y);
}

void copy(Recorder& rec, const Tensor& src, const Tensor& dst) {
  same_numel("copy", src, dst);
  uint32_t n = uint32_t(src.numel());
  copy2d(rec, src, dst, {1, n, 1, n, n, n, 0, 0, 0.0f});
}

static void binary(Recorder& rec, const char* op, int code, float a, float b, const Tensor& x, const Tensor& y, const Tensor& z) {
  same_numel(op, x, y);
  same_numel(op, x, z);
  Context& ctx = rec.context();
  AlignedArg bx = aligned_arg(x, Access::Read), by = aligned_arg(y, Access::Read), bz = aligned_arg(z, Access::Write);
  AlignedArg tx = texel_arg(x), ty = texel_arg(y);
  const bool v4 = vec4_fits(x.numel(), {tx, ty, bz});
  const uint32_t w = v4 ? 4 : 1;
  struct {
    uint32_t n;
    float a, b;
    uint32_t xo, yo, zo;
  } push{uint32_t(x.numel()) / w, a, b, (v4 ? tx.offset : bx.offset) / w, (v4 ? ty.offset : by.offset) / w, bz.offset / w};
  auto g = grid_1d(ctx, push.n, kLocal);
  auto& p = pipeline(ctx, "eltwise", std::string(op) + (v4 ? "_vec4" : ""),
                     {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::Texel, BindingKind::Texel},
                     {kLocal, uint32_t(code), v4 ? 1u : 0u}, sizeof push);
  rec.dispatch(p, {bx.arg, by.arg, bz.arg, tx.arg, ty.arg}, push, g.x, g.y);
}

void add(Recorder& rec, const Tensor& x, const Tensor& y, const Tensor& z) { binary(rec, "add", 0, 1, 1, x, y, z); }
void mul(Recorder& rec, const Tensor& x, const Tensor& y, const Tensor& z) { binary(rec, "mul", 1, 1, 0, x, y, z); }
void axpy(Recorder& rec, float a, const Tensor& x, const Tensor& y) { binary(rec, "axpy", 0, a, 1, x, y, y); }

static constexpr uint64_t kSumChunk = 64;

int64_t sum_scratch_size(int64_t n) {
  int64_t total = 0;
  for (int64_t parts = (n + kSumChunk - 1) / kSumChunk; parts > 1; parts = (parts + kSumChunk - 1) / kSumChunk) total += parts;
  return total;
}

namespace {

// Levels of reduce_sum until one value is left; the first squares when `squares`.
void reduce(Recorder& rec, const char* op, bool squares, const Tensor& x, const Tensor& result, const Tensor& scratch) {
  if (!x.defined() || !result.defined()) fail(op, "undefined tensor");
  if (result.numel() != 1) fail(op, "result must hold one element, not " + shape_string(result.shape()));
  const int64_t need = sum_scratch_size(x.numel());
  if (need > 0 && (!scratch.defined() || scratch.numel() < need))
    fail(op, "scratch of " + std::to_string(need) + " elements needed for " + shape_string(x.shape()));
  Context& ctx = rec.context();
  Tensor level = x;
  uint64_t n = uint64_t(x.numel());
  int64_t used = 0;
  bool first = true;
  do {
    uint64_t parts = (n + kSumChunk - 1) / kSumChunk;
    Tensor next = parts == 1 ? result : scratch.reshape({-1}).slice(used, used + int64_t(parts));
    used += parts == 1 ? 0 : int64_t(parts);
    AlignedArg src = aligned_arg(level, Access::Read), dst = aligned_arg(next, Access::Write);
    struct {
      uint32_t n, chunk, src_off, dst_off;
    } push{uint32_t(n), uint32_t(kSumChunk), src.offset, dst.offset};
    auto g = grid_1d(ctx, parts, kLocal);
    const bool sq = squares && first;
    rec.dispatch(pipeline(ctx, "reduce_sum", sq ? "sum_of_squares" : "sum", {BindingKind::Storage, BindingKind::Storage},
                          {kLocal, sq ? 1u : 0u}, 16),
                 {src.arg, dst.arg}, push, g.x, g.y);
    level = next;
    n = parts;
    first = false;
  } while (n > 1);
}

}  // namespace

void sum(Recorder& rec, const Tensor& x, const Tensor& result, const Tensor& scratch) {
  reduce(rec, "sum", false, x, result, scratch);
}

void sum_of_squares(Recorder& rec, const Tensor& x, const Tensor& result, const Tensor& scratch) {
  reduce(rec, "sum_of_squares", true, x, result, scratch);
}

void sum(Recorder& rec, const Tensor& x, const Tensor& result) {
  const int64_t need = sum_scratch_size(x.defined() ? x.numel() : 0);
  sum(rec, x, result, need > 0 ? Tensor::empty(rec.context(), {need}) : Tensor());
}

}  // namespace nvs::kernels
