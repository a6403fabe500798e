#include "pool.hpp"

#include "dispatch.hpp"
#include "elementwise.hpp"

namespace nvs::kernels {

MaxPool::MaxPool(Context& ctx, const Shape& input, std::array<int, 3> kernel, std::array<int, 3> stride, std::array<int, 3> padding)
    : in_(input) {
  const int dims = int(input.size()) - 2;
  const std::string op = "maxpool" + std::to_string(dims) + "d";
  if (dims != 2 && dims != 3) fail("maxpool", "needs 4-D or 5-D input, got " + shape_string(input));
  for (int64_t v : input)
    if (v <= 0) fail(op, "zero-sized input " + shape_string(input));
  out_ = {input[0], input[1]};
  for (int a = 3 - dims; a < 3; ++a) {
    id_[a] = input[size_t(2 + a - (3 - dims))];
    k_[a] = kernel[a], s_[a] = stride[a] == 0 ? kernel[a] : stride[a], p_[a] = padding[a];
    if (k_[a] < 1 || s_[a] < 1 || p_[a] < 0) fail(op, "kernel and stride must be positive, padding non-negative");
    if (2 * p_[a] > k_[a]) fail(op, "padding " + std::to_string(p_[a]) + " must be at most half the kernel " + std::to_string(k_[a]));
    const int64_t span = id_[a] + 2 * p_[a] - k_[a];
    if (span < 0)
      fail(op, "kernel " + std::to_string(k_[a]) + " larger than the padded input " + shape_string(input));
    od_[a] = span / s_[a] + 1;
    out_.push_back(od_[a]);
  }
  argmax_ = Tensor::empty(ctx, {shape_numel(out_)});
}

void MaxPool::record(Recorder& rec, bool backward, const Tensor& src, const Tensor& dst) const {
  Context& ctx = rec.context();
  AlignedArg s = aligned_arg(src, Access::Read), d = aligned_arg(dst, Access::Write);
  AlignedArg a = aligned_arg(argmax_, backward ? Access::Read : Access::Write);
  AlignedArg st = texel_arg(src, BindingKind::TexelScalar);
  const std::array<int64_t, 3>& dd0 = backward ? id_ : od_;
  // The backward scatters where windows do not overlap (after a zero fill: 2x faster than
  // gathering there), else gathers. Forward and gathers take four consecutive dst elements per
  // invocation where dst is whole vec4s (one index decomposition, vec4 stores; the small
  // preset's 10x10 pooled rows: maxpool2d's forward 1.22-1.62 -> 0.75-1.13 ms), the scatter
  // four outputs where output planes are.
  const bool scatter = backward && s_[0] >= k_[0] && s_[1] >= k_[1] && s_[2] >= k_[2];
  const bool x4 = scatter ? (od_[0] * od_[1] * od_[2]) % 4 == 0 && a.offset % 4 == 0
                          : shape_numel(backward ? in_ : out_) % 4 == 0 && d.offset % 4 == 0 && (backward || a.offset % 4 == 0);
  const bool arg4 = x4 && (scatter || !backward);  // argmax read or written as ivec4s
  if (scatter) fill(rec, dst, 0.0f);
  // The plane, slice and row sizes of what the invocations run over divide the flat index.
  const std::array<int64_t, 3>& dd = scatter ? od_ : dd0;
  const int64_t w = x4 ? 4 : 1;
  struct {
    FastDivisor div_plane, div_slice, div_row;  // first: uvec2s are 8-byte aligned in the shader's block
    int32_t total, id, ih, iw, od, oh, ow, src_off, arg_off, dst_off, src_texel_off;
  } p{fast_divisor(uint32_t(dd[0] * dd[1] * dd[2] / (scatter ? w : 1))), fast_divisor(uint32_t(scatter ? 1 : dd[1] * dd[2])), fast_divisor(uint32_t(scatter ? 1 : dd[2])),
      int32_t(shape_numel(backward && !scatter ? in_ : out_) / w), int32_t(id_[0]), int32_t(id_[1]), int32_t(id_[2]), int32_t(od_[0]),
      int32_t(od_[1]), int32_t(od_[2]), int32_t(s.offset), int32_t(arg4 ? a.offset / 4 : a.offset), int32_t(scatter ? d.offset : d.offset / w),
      int32_t(st.offset)};
  constexpr uint32_t kLocal = 256;
  auto grid = grid_1d(ctx, uint64_t(p.total), kLocal);
  std::vector<uint32_t> spec{kLocal, backward ? 1u : 0u};
  for (const auto* v : {&k_, &s_, &p_})
    for (int64_t e : *v) spec.push_back(uint32_t(e));
  spec.push_back(scatter ? 1u : 0u);
  spec.push_back(x4 ? 1u : 0u);
  spec.push_back(st.whole ? 1u : 0u);
  const std::string name = std::string(backward ? "maxpool_backward" : "maxpool_forward") + (x4 ? "_x4" : "") + (st.whole ? "" : "_storage");
  rec.dispatch(pipeline(ctx, "maxpool", name,
                        {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::TexelScalar}, spec, sizeof p),
               {s.arg, a.arg, d.arg, st.arg}, p, grid.x, grid.y);
}

static void check(const char* pass, const char* what, const Tensor& t, const Shape& want) {
  if (!t.defined()) fail(std::string("maxpool ") + pass, std::string(what) + " is undefined");
  if (t.shape() != want)
    fail(std::string("maxpool ") + pass, std::string(what) + " is " + shape_string(t.shape()) + ", expected " + shape_string(want));
}

void MaxPool::forward(Recorder& rec, const Tensor& x, const Tensor& y) const {
  check("forward", "input", x, in_);
  check("forward", "output", y, out_);
  record(rec, false, x, y);
}

void MaxPool::backward(Recorder& rec, const Tensor& gy, const Tensor& gx) const {
  check("backward", "output gradient", gy, out_);
  check("backward", "input gradient", gx, in_);
  record(rec, true, gy, gx);
}

}  // namespace nvs::kernels
