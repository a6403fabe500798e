#include "reduce.hpp"

#include "dispatch.hpp"

namespace nvs::kernels {

namespace {

struct ChannelPush {
  int32_t batch, channels, spatial;
  float scale, beta;
  int32_t a_off, b_off, mean_off, s0_off, s1_off, a4_off, b4_off, y_off, y4_off;
  float param;
};

// x is N x C x S (any trailing shape flattened into S); mode as in channel_reduce.comp.
void channel_reduce(Recorder& rec, const char* op, int mode, const Tensor& x, const Tensor* dy, const Tensor* mean,
                    const Tensor& s0, const Tensor* s1, float scale, float beta, Act act = Act::Identity,
                    const Tensor* y = nullptr, float act_param = 0.0f) {
  if (!x.defined() || !s0.defined()) fail(op, "undefined tensor");
  if (x.dims() < 2) fail(op, "needs N x C x ... input, got " + shape_string(x.shape()));
  const int64_t n = x.size(0), c = x.size(1), s = x.numel() / (n * c);
  auto need_c = [&](const Tensor* t, const char* what) {
    if (t && (!t->defined() || t->numel() != c))
      fail(op, std::string(what) + " must have " + std::to_string(c) + " elements for input " + shape_string(x.shape()));
  };
  need_c(&s0, "result");
  need_c(mean, "mean");
  need_c(s1, "second result");
  if (dy && (!dy->defined() || dy->shape() != x.shape())) fail(op, "gradient shape differs from input " + shape_string(x.shape()));
  if (act != Act::Identity && (!y || !y->defined() || y->numel() != x.numel()))
    fail(op, std::string("the output of the fused ") + act_name(act) + " must be as large as input " + shape_string(x.shape()));
  Context& ctx = rec.context();
  AlignedArg ga = aligned_arg(x, Access::Read);
  AlignedArg gb = dy ? aligned_arg(*dy, Access::Read) : ga;
  AlignedArg gm = mean ? aligned_arg(*mean, Access::Read) : ga;
  const Access out_access = beta == 0.0f ? Access::Write : Access::ReadWrite;
  AlignedArg g0 = aligned_arg(s0, out_access);
  AlignedArg g1 = s1 ? aligned_arg(*s1, out_access) : aligned_arg(s0, out_access);
  AlignedArg ta = texel_arg(x), tb = dy ? texel_arg(*dy) : ta;
  const bool fused = act != Act::Identity;
  AlignedArg gy = fused ? aligned_arg(*y, Access::Read) : ga, ty = fused ? texel_arg(*y) : ta;
  ChannelPush p{int32_t(n), int32_t(c), int32_t(s), scale, beta, int32_t(ga.offset), int32_t(gb.offset), int32_t(gm.offset),
                int32_t(g0.offset), int32_t(g1.offset), int32_t(ta.offset), int32_t(tb.offset), int32_t(gy.offset), int32_t(ty.offset),
                act_param};
  constexpr uint32_t kLocal = 64;
  const bool v4 = vec4_fits(0, {ta, tb, ty});  // the shader masks the texels planes share
  auto& pl = pipeline(ctx, "channel_reduce",
                      std::string("channel_reduce") + char('0' + mode) + (fused ? std::string("_") + act_name(act) : "") + (v4 ? "_vec4" : ""),
                      {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::Storage,
                       BindingKind::Texel, BindingKind::Texel, BindingKind::Storage, BindingKind::Texel},
                      {kLocal, uint32_t(mode), v4 ? 1u : 0u, uint32_t(act)}, sizeof p);
  rec.dispatch(pl, {ga.arg, gb.arg, gm.arg, g0.arg, s1 ? g1.arg : g0.arg, ta.arg, tb.arg, gy.arg, ty.arg}, p, uint32_t(c));
}

}  // namespace

void channel_sum(Recorder& rec, const Tensor& x, const Tensor& out, float beta, float scale) {
  channel_reduce(rec, "channel_sum", 0, x, nullptr, nullptr, out, nullptr, scale, beta);
}
void channel_moments(Recorder& rec, const Tensor& x, const Tensor& mean, const Tensor& var) {
  const int64_t count = x.defined() && x.dims() >= 2 ? x.numel() / x.size(1) : 1;
  channel_reduce(rec, "channel_moments", 1, x, nullptr, nullptr, mean, &var, 1.0f / float(count), 0.0f);
}
void channel_dot(Recorder& rec, const Tensor& x, const Tensor& dy, const Tensor& mean, const Tensor& s0, const Tensor& s1,
                 float scale, Act act, const Tensor& y, float act_param) {
  channel_reduce(rec, "channel_dot", 2, x, &dy, &mean, s0, &s1, scale, 0.0f, act, &y, act_param);
}

void sum_rows(Recorder& rec, const Tensor& src, const Tensor& dst, int64_t rows, float beta) {
  if (!src.defined() || !dst.defined()) fail("sum_rows", "undefined tensor");
  const int64_t n = dst.numel();
  if (rows < 1 || src.numel() < rows * n)
    fail("sum_rows", std::to_string(rows) + " rows of " + std::to_string(n) + " do not fit " + shape_string(src.shape()));
  Context& ctx = rec.context();
  AlignedArg s = aligned_arg(src, Access::Read), d = aligned_arg(dst, beta == 0.0f ? Access::Write : Access::ReadWrite);
  struct {
    int32_t n, rows;
    float beta;
    int32_t src_off, dst_off;
  } p{int32_t(n), int32_t(rows), beta, int32_t(s.offset), int32_t(d.offset)};
  auto g = grid_1d(ctx, uint64_t(n), 256);
  rec.dispatch(pipeline(ctx, "sum_rows", "sum_rows", {BindingKind::Storage, BindingKind::Storage}, {256}, sizeof p), {s.arg, d.arg},
               p, g.x, g.y);
}

}  // namespace nvs::kernels
