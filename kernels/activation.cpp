#include "activation.hpp"

#include "dispatch.hpp"
#include "elementwise.hpp"

namespace nvs::kernels {

const char* act_name(Act a) {
  switch (a) {
    case Act::Relu: return "relu";
    case Act::LeakyRelu: return "leaky_relu";
    case Act::Elu: return "elu";
    case Act::Sigmoid: return "sigmoid";
    case Act::Clamp01: return "clamp01";
    default: return "identity";
  }
}

float act_default_param(Act a) { return a == Act::LeakyRelu ? 0.2f : a == Act::Elu ? 1.0f : 0.0f; }

namespace {

void pointwise(Recorder& rec, const char* op, Act a, bool backward, const Tensor& in, const Tensor* g, const Tensor& out,
               float param, float s) {
  if (!in.defined() || !out.defined() || (g && !g->defined())) fail(op, "undefined tensor");
  if (in.numel() != out.numel() || (g && g->numel() != in.numel()))
    fail(op, "shapes " + shape_string(in.shape()) + (g ? " / " + shape_string(g->shape()) : "") + " and " + shape_string(out.shape()) +
                 " differ in size");
  Context& ctx = rec.context();
  AlignedArg ga = aligned_arg(in, Access::Read), go = aligned_arg(out, Access::Write);
  AlignedArg gg = g ? aligned_arg(*g, Access::Read) : ga;
  AlignedArg ta = texel_arg(in), tg = g ? texel_arg(*g) : ta;
  const bool v4 = vec4_fits(in.numel(), {ta, tg, go});
  const int32_t w = v4 ? 4 : 1;
  struct {
    int32_t n;
    float param, scale;
    int32_t a_off, g_off, o_off, a4_off, g4_off;
  } p{int32_t(in.numel()) / w, param, s, int32_t(ga.offset), int32_t(gg.offset), int32_t(go.offset) / w, int32_t(ta.offset) / 4,
      int32_t(tg.offset) / 4};
  constexpr uint32_t kLocal = 256;
  auto grid = grid_1d(ctx, uint64_t(p.n), kLocal);
  const std::string name = std::string(act_name(a)) + (backward ? "_backward" : "_forward") + (v4 ? "_vec4" : "");
  rec.dispatch(pipeline(ctx, "pointwise", name,
                        {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::Texel, BindingKind::Texel},
                        {kLocal, uint32_t(a), backward ? 1u : 0u, v4 ? 1u : 0u}, sizeof p),
               {ga.arg, gg.arg, go.arg, ta.arg, tg.arg}, p, grid.x, grid.y);
}

}  // namespace

void activation_forward(Recorder& rec, Act a, const Tensor& x, const Tensor& y, float param) {
  pointwise(rec, act_name(a), a, false, x, nullptr, y, param, 1.0f);
}
void activation_backward(Recorder& rec, Act a, const Tensor& saved, const Tensor& gy, const Tensor& gx, float param) {
  pointwise(rec, act_name(a), a, true, saved, &gy, gx, param, 1.0f);
}
void scale(Recorder& rec, float s, const Tensor& x, const Tensor& y) { pointwise(rec, "scale", Act::Identity, false, x, nullptr, y, 0.0f, s); }

// Along axis 1 an N x C x S tensor is N rows of C * S: each input is a column block.
static void channel_block(const char* op, const Tensor& whole, const Tensor& part, int64_t begin) {
  if (!whole.defined() || !part.defined()) fail(op, "undefined tensor");
  bool ok = whole.dims() >= 2 && part.dims() == whole.dims() && whole.size(0) == part.size(0) && begin >= 0 &&
            begin + part.size(1) <= whole.size(1);
  for (int a = 2; ok && a < whole.dims(); ++a) ok = whole.size(a) == part.size(a);
  if (!ok) fail(op, shape_string(part.shape()) + " at channel " + std::to_string(begin) + " does not fit " + shape_string(whole.shape()));
}

void concat_channels(Recorder& rec, const std::vector<Tensor>& inputs, const Tensor& out) {
  int64_t begin = 0;
  for (const Tensor& t : inputs) {
    channel_block("concat_channels", out, t, begin);
    begin += t.size(1);
  }
  if (begin != out.size(1))
    fail("concat_channels", "inputs have " + std::to_string(begin) + " channels, output " + shape_string(out.shape()));
  begin = 0;
  for (const Tensor& t : inputs) {
    const int64_t rows = t.size(0), cols = t.numel() / rows, ld = out.numel() / rows;
    copy2d(rec, t, out, {uint32_t(rows), uint32_t(cols), uint32_t(rows), uint32_t(cols), uint32_t(cols), uint32_t(ld), 0,
                         uint32_t(begin * (cols / t.size(1))), 0.0f});
    begin += t.size(1);
  }
}

void slice_channels(Recorder& rec, const Tensor& x, int64_t begin, const Tensor& out) {
  channel_block("slice_channels", x, out, begin);
  const int64_t rows = out.size(0), cols = out.numel() / rows, ld = x.numel() / rows;
  copy2d(rec, x, out, {uint32_t(rows), uint32_t(cols), uint32_t(rows), uint32_t(cols), uint32_t(ld), uint32_t(cols),
                       uint32_t(begin * (cols / out.size(1))), 0, 0.0f});
}

}  // namespace nvs::kernels
