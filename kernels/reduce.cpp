#include "reduce.hpp"

#include "dispatch.hpp"

namespace nvs::kernels {

namespace {

struct ChannelPush {
  ChannelSpan span;
  float scale, beta;
  int32_t mean_off, s0_off, s1_off;
};

// x is N x C x S (any trailing shape flattened into S); mode as in channel_reduce.comp.
void channel_reduce(Recorder& rec, const char* op, int mode, const Tensor& x, const Tensor* dy, const Tensor* mean,
                    const Tensor& s0, const Tensor* s1, float scale, float beta, Act act = Act::Identity,
                    const Tensor* y = nullptr, float act_param = 0.0f) {
  if (!x.defined() || !s0.defined()) fail(op, "undefined tensor");
  if (x.dims() < 2) fail(op, "needs N x C x ... input, got " + shape_string(x.shape()));
  const int64_t c = x.size(1);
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
  ChannelOperands in = channel_operands(x, dy, act == Act::Identity ? nullptr : y, act_param);
  AlignedArg gm = aligned_arg(mean ? *mean : x, Access::Read);
  const Access out_access = beta == 0.0f ? Access::Write : Access::ReadWrite;
  AlignedArg g0 = aligned_arg(s0, out_access), g1 = aligned_arg(s1 ? *s1 : s0, out_access);
  ChannelPush p{in.span, scale, beta, int32_t(gm.offset), int32_t(g0.offset), int32_t(g1.offset)};
  in.kinds.insert(in.kinds.end(), 3, BindingKind::Storage);
  in.args.insert(in.args.end(), {gm.arg, g0.arg, g1.arg});
  const std::string name = std::string("channel_reduce") + char('0' + mode) + (act != Act::Identity ? std::string("_") + act_name(act) : "") +
                           (in.vec4 ? "_vec4" : "");
  rec.dispatch(pipeline(ctx, "channel_reduce", name, in.kinds, {channel_local(ctx), uint32_t(mode), in.vec4 ? 1u : 0u, uint32_t(act)}, sizeof p),
               in.args, &p, sizeof p, uint32_t(c));
}

}  // namespace

ChannelOperands channel_operands(const Tensor& a, const Tensor* b, const Tensor* y, float param) {
  const Tensor& bt = b ? *b : a;
  const Tensor& yt = y ? *y : a;
  AlignedArg ga = aligned_arg(a, Access::Read), gb = aligned_arg(bt, Access::Read), gy = aligned_arg(yt, Access::Read);
  AlignedArg ta = texel_arg(a), tb = texel_arg(bt), ty = texel_arg(yt);
  const int64_t n = a.size(0), c = a.size(1);
  ChannelOperands o;
  o.args = {ga.arg, gb.arg, gy.arg, ta.arg, tb.arg, ty.arg};
  o.kinds = {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::Texel, BindingKind::Texel, BindingKind::Texel};
  o.span = {int32_t(n), int32_t(c), int32_t(a.numel() / (n * c)), int32_t(ga.offset), int32_t(gb.offset), int32_t(gy.offset),
            int32_t(ta.offset), int32_t(tb.offset), int32_t(ty.offset), param};
  o.vec4 = vec4_fits(0, {ta, tb, ty});  // the shader masks the texels planes share
  return o;
}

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
