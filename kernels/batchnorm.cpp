#include "batchnorm.hpp"

#include "dispatch.hpp"
#include "reduce.hpp"

namespace nvs::kernels {

constexpr uint32_t kApplyLocal = 256;  // invocations per workgroup of batchnorm_apply.comp

BatchNorm::BatchNorm(Context& ctx, const Shape& input, Act act, float act_param, float eps, float momentum)
    : shape_(input), act_(act), act_param_(act_param), eps_(eps), momentum_(momentum) {
  if (input.size() < 3) fail("batchnorm", "needs N x C x spatial input, got " + shape_string(input));
  for (int64_t v : input)
    if (v <= 0) fail("batchnorm", "zero-sized input " + shape_string(input));
  if (act == Act::Clamp01 || act == Act::Sigmoid) fail("batchnorm", std::string("cannot fuse ") + act_name(act));
  // The apply pass's grid: kApplyLocal positions of a plane per workgroup along x, channels
  // along y, samples along z (apply()).
  const auto& limits = ctx.profile().max_workgroup_count;
  const int64_t spatial = shape_numel(input) / (input[0] * input[1]);
  if ((spatial + kApplyLocal - 1) / kApplyLocal > limits[0] || input[1] > limits[1] || input[0] > limits[2])
    fail("batchnorm", "input " + shape_string(input) + " needs more workgroups than this device allows");
  stats_ = Tensor::empty(ctx, {7, input[1]});
}

void BatchNorm::check(const char* pass, const char* what, const Tensor& t, const Shape& want) const {
  if (!t.defined()) fail(std::string("batchnorm ") + pass, std::string(what) + " is undefined");
  if (t.shape() != want)
    fail(std::string("batchnorm ") + pass,
         std::string(what) + " is " + shape_string(t.shape()) + ", expected " + shape_string(want) + " for input " + shape_string(shape_));
}

void BatchNorm::stats(Recorder& rec, int mode, const Tensor& gamma, const Tensor& beta, const Tensor& rm, const Tensor& rv,
                      const Tensor& dgamma, const Tensor& dbeta, float accumulate) {
  Context& ctx = rec.context();
  const Tensor& any = stats_;
  auto arg = [&](const Tensor& t, Access a) { return aligned_arg(t.defined() ? t : any, a); };
  AlignedArg s = arg(stats_, Access::ReadWrite), g = arg(gamma, Access::Read), b = arg(beta, Access::Read);
  AlignedArg m = arg(rm, mode == 0 ? Access::ReadWrite : Access::Read), v = arg(rv, mode == 0 ? Access::ReadWrite : Access::Read);
  AlignedArg dg = arg(dgamma, Access::ReadWrite), db = arg(dbeta, Access::ReadWrite);
  const int64_t n = shape_numel(shape_) / channels();
  struct {
    int32_t channels;
    float n, eps, momentum, accumulate;
    int32_t st_off, gamma_off, beta_off, rmean_off, rvar_off, dgamma_off, dbeta_off;
  } p{int32_t(channels()), float(n), eps_, momentum_, accumulate, int32_t(s.offset), int32_t(g.offset), int32_t(b.offset),
      int32_t(m.offset), int32_t(v.offset), int32_t(dg.offset), int32_t(db.offset)};
  static const char* names[] = {"batchnorm_stats_train", "batchnorm_stats_eval", "batchnorm_stats_backward"};
  std::vector<BindingKind> kinds(7, BindingKind::Storage);
  rec.dispatch(pipeline(ctx, "batchnorm_stats", names[mode], kinds, {uint32_t(mode)}, sizeof p),
               {s.arg, g.arg, b.arg, m.arg, v.arg, dg.arg, db.arg}, p, uint32_t((channels() + 63) / 64));
}

void BatchNorm::forward(Recorder& rec, const Tensor& x, const Tensor& gamma, const Tensor& beta, const Tensor& running_mean,
                        const Tensor& running_var, const Tensor& y, bool training) {
  const Shape c{channels()};
  check("forward", "input", x, shape_);
  check("forward", "output", y, shape_);
  check("forward", "weight", gamma, c);
  check("forward", "bias", beta, c);
  check("forward", "running_mean", running_mean, c);
  check("forward", "running_var", running_var, c);
  Tensor xs = x.reshape({shape_[0], shape_[1], -1});
  if (training) {
    Tensor mean = stats_.slice(0, 1).reshape(c), var = stats_.slice(1, 2).reshape(c);
    channel_moments(rec, xs, mean, var);
  }
  stats(rec, training ? 0 : 1, gamma, beta, running_mean, running_var, Tensor(), Tensor(), 0.0f);
  trained_ = training;
  apply(rec, false, x, x, y, x);
}

void BatchNorm::backward(Recorder& rec, const Tensor& x, const Tensor& y, const Tensor& gy, const Tensor& gx, const Tensor& dgamma,
                         const Tensor& dbeta, bool accumulate) {
  const Shape c{channels()};
  check("backward", "input", x, shape_);
  check("backward", "output gradient", gy, shape_);
  check("backward", "input gradient", gx, shape_);
  check("backward", "weight gradient", dgamma, c);
  check("backward", "bias gradient", dbeta, c);
  if (act_ != Act::Identity) check("backward", "output", y, shape_);
  // The activation's backward is fused into both passes over gy (its output y read beside).
  Tensor s0 = stats_.slice(5, 6).reshape(c), s1 = stats_.slice(6, 7).reshape(c), mean = stats_.slice(0, 1).reshape(c);
  const Shape ncs{shape_[0], shape_[1], -1};
  channel_dot(rec, x.reshape(ncs), gy.reshape(ncs), mean, s0, s1, 1.0f, act_, act_ == Act::Identity ? Tensor() : y.reshape(ncs), act_param_);
  stats(rec, 2, Tensor(), Tensor(), Tensor(), Tensor(), dgamma, dbeta, accumulate ? 1.0f : 0.0f);
  apply(rec, true, x, gy, gx, act_ == Act::Identity ? x : y);
}

void BatchNorm::apply(Recorder& rec, bool backward, const Tensor& x, const Tensor& g, const Tensor& out, const Tensor& y) const {
  Context& ctx = rec.context();
  AlignedArg ax = aligned_arg(x, Access::Read), as = texel_arg(stats_, BindingKind::TexelScalar), ag = aligned_arg(g, Access::Read);
  AlignedArg ao = aligned_arg(out, Access::Write);
  const int64_t spatial = shape_numel(shape_) / (shape_[0] * channels());
  AlignedArg tx = texel_arg(x), tg = texel_arg(g);
  AlignedArg ay = aligned_arg(y, Access::Read), ty = texel_arg(y);
  const bool v4 = vec4_fits(0, {tx, tg, ty, ao});  // the shader masks the texels planes share
  const int32_t w = v4 ? 4 : 1;
  struct {
    int32_t spatial, channels;
    float param, n;
    int32_t x_off, st_off, g_off, o_off, y_off;
  } p{int32_t(spatial), int32_t(channels()), act_param_, float(shape_numel(shape_) / channels()),
      int32_t(v4 ? tx.offset : ax.offset) / w, int32_t(as.offset), int32_t(v4 ? tg.offset : ag.offset) / w, int32_t(ao.offset) / w,
      int32_t(v4 ? ty.offset : ay.offset) / w};
  // x: the texels (elements) of a plane, as many as the plane that straddles the most; y:
  // channels; z: samples (the constructor checked that these fit).
  const int64_t per_plane = !v4 ? spatial : spatial % 4 ? (spatial + 6) / 4 : spatial / 4;
  const uint32_t gx = uint32_t((per_plane + kApplyLocal - 1) / kApplyLocal), gy = uint32_t(channels()), gz = uint32_t(shape_[0]);
  const std::string name = std::string("batchnorm_") + act_name(act_) +
                           (backward ? (trained_ ? "_backward_train" : "_backward_eval") : "_forward") + (v4 ? "_vec4" : "");
  rec.dispatch(pipeline(ctx, "batchnorm_apply", name,
                        {BindingKind::Storage, BindingKind::TexelScalar, BindingKind::Storage, BindingKind::Storage, BindingKind::Texel,
                         BindingKind::Texel, BindingKind::Storage, BindingKind::Texel},
                        {kApplyLocal, uint32_t(act_), backward ? 1u : 0u, trained_ ? 1u : 0u, v4 ? 1u : 0u}, sizeof p),
               {ax.arg, as.arg, ag.arg, ao.arg, tx.arg, tg.arg, ay.arg, ty.arg}, p, gx, gy, gz);
}

}  // namespace nvs::kernels
