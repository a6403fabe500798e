#include "softmax.hpp"

#include "dispatch.hpp"

namespace nvs::kernels {

static void softmax(Recorder& rec, bool backward, const Tensor& a, const Tensor* g, const Tensor& out, int axis) {
  const char* op = backward ? "softmax backward" : "softmax";
  if (!a.defined() || !out.defined() || (g && !g->defined())) fail(op, "undefined tensor");
  if (a.shape() != out.shape() || (g && g->shape() != a.shape()))
    fail(op, "shapes differ: " + shape_string(a.shape()) + " and " + shape_string(out.shape()));
  const int dims = a.dims();
  if (axis < 0) axis += dims;
  if (axis < 0 || axis >= dims) fail(op, "axis " + std::to_string(axis) + " out of range for " + shape_string(a.shape()));
  int64_t outer = 1, inner = 1;
  for (int i = 0; i < axis; ++i) outer *= a.size(i);
  for (int i = axis + 1; i < dims; ++i) inner *= a.size(i);
  Context& ctx = rec.context();
  AlignedArg ga = aligned_arg(a, Access::Read), go = aligned_arg(out, Access::Write);
  AlignedArg gg = g ? aligned_arg(*g, Access::Read) : ga;
  AlignedArg ta = texel_arg(a), tg = g ? texel_arg(*g) : ta;
  const bool v4 = vec4_fits(inner, {ta, tg, go});  // every line starts on a vec4 too
  const int32_t w = v4 ? 4 : 1;
  if (v4) ga.offset = ta.offset, gg.offset = tg.offset;  // the VEC4 path reads the texel views
  struct {
    FastDivisor div_inner;
    int32_t outer, axis, inner, a_off, g_off, o_off;
  } p{fast_divisor(uint32_t(inner / w)), int32_t(outer), int32_t(a.size(axis)), int32_t(inner / w),
      int32_t(ga.offset / w), int32_t(gg.offset / w), int32_t(go.offset / w)};
  constexpr uint32_t kLocal = 64;
  constexpr int64_t kMaxUnrolled = 16;  // the model's axes: 2 (fusion of a pair), 11 (the view head)
  const uint32_t len = a.size(axis) <= kMaxUnrolled ? uint32_t(a.size(axis)) : 0u;
  auto grid = grid_1d(ctx, uint64_t(outer * inner / w), kLocal);
  const std::string name = std::string(backward ? "softmax_backward" : "softmax_forward") + (v4 ? "_vec4" : "") +
                           (len ? "_len" + std::to_string(len) : "");
  rec.dispatch(pipeline(ctx, "softmax", name,
                        {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::Texel, BindingKind::Texel},
                        {kLocal, backward ? 1u : 0u, v4 ? 1u : 0u, len}, sizeof p),
               {ga.arg, gg.arg, go.arg, ta.arg, tg.arg}, p, grid.x, grid.y);
}

void softmax_forward(Recorder& rec, const Tensor& x, const Tensor& y, int axis) { softmax(rec, false, x, nullptr, y, axis); }
void softmax_backward(Recorder& rec, const Tensor& y, const Tensor& gy, const Tensor& gx, int axis) {
  softmax(rec, true, y, &gy, gx, axis);
}

}  // namespace nvs::kernels
