#include "batchnorm.hpp"

#include "dispatch.hpp"
#include "reduce.hpp"

namespace nvs::kernels {

// Invocations per workgroup of batchnorm_apply.comp's split plan (its per-channel plan's:
// channel_local()).
constexpr uint32_t kApplyLocal = 256;

BatchNorm::BatchNorm(Context& ctx, const Shape& input, Act act, float act_param, float eps, float momentum, BnPlan plan)
    : shape_(input), act_(act), act_param_(act_param), eps_(eps), momentum_(momentum) {
  if (input.size() < 3) fail("batchnorm", "needs N x C x spatial input, got " + shape_string(input));
  for (int64_t v : input)
    if (v <= 0) fail("batchnorm", "zero-sized input " + shape_string(input));
  if (act == Act::Clamp01 || act == Act::Sigmoid) fail("batchnorm", std::string("cannot fuse ") + act_name(act));
  // The split plan's apply grid: kApplyLocal positions of a plane per workgroup along x,
  // channels along y, samples along z (apply()); the per-channel plan's, channels along x.
  const auto& limits = ctx.profile().max_workgroup_count;
  const int64_t spatial = shape_numel(input) / (input[0] * input[1]);
  if ((spatial + kApplyLocal - 1) / kApplyLocal > limits[0] || input[1] > limits[1] || input[0] > limits[2])
    fail("batchnorm", "input " + shape_string(input) + " needs more workgroups than this device allows");
  per_channel_ = plan == BnPlan::Auto ? ctx.profile().type == DeviceType::Cpu : plan == BnPlan::PerChannel;
  stats_ = Tensor::empty(ctx, {7, input[1]});
}

void BatchNorm::check(const char* pass, const char* what, const Tensor& t, const Shape& want) const {
  if (!t.defined()) fail(std::string("batchnorm ") + pass, std::string(what) + " is undefined");
  if (t.shape() != want)
    fail(std::string("batchnorm ") + pass,
         std::string(what) + " is " + shape_string(t.shape()) + ", expected " + shape_string(want) + " for input " + shape_string(shape_));
}

// stats_ stands in for the tensors not given.
BatchNorm::Coefficients BatchNorm::coefficients(const Tensor& gamma, const Tensor& beta, const Tensor& rm, const Tensor& rv,
                                                const Tensor& dgamma, const Tensor& dbeta, bool training) const {
  auto arg = [&](const Tensor& t, Access a) { return aligned_arg(t.defined() ? t : stats_, a); };
  const AlignedArg s = arg(stats_, Access::ReadWrite), g = arg(gamma, Access::Read), b = arg(beta, Access::Read);
  const Access running = training ? Access::ReadWrite : Access::Read;
  const AlignedArg m = arg(rm, running), v = arg(rv, running);
  const AlignedArg dg = arg(dgamma, Access::ReadWrite), db = arg(dbeta, Access::ReadWrite);
  Coefficients c;
  c.args = {s.arg, g.arg, b.arg, m.arg, v.arg, dg.arg, db.arg};
  c.offsets = {int32_t(channels()), int32_t(s.offset), int32_t(g.offset), int32_t(b.offset),
               int32_t(m.offset), int32_t(v.offset), int32_t(dg.offset), int32_t(db.offset)};
  return c;
}

void BatchNorm::stats(Recorder& rec, int mode, const Coefficients& k, float accumulate) {
  const int64_t n = shape_numel(shape_) / channels();
  struct {
    Bindings b;
    float n, eps, momentum, accumulate;
  } p{k.offsets, float(n), eps_, momentum_, accumulate};
  static const char* names[] = {"batchnorm_stats_train", "batchnorm_stats_eval", "batchnorm_stats_backward"};
  rec.dispatch(pipeline(rec.context(), "batchnorm_stats", names[mode], std::vector<BindingKind>(7, BindingKind::Storage), {uint32_t(mode)},
                        sizeof p),
               k.args, &p, sizeof p, uint32_t((channels() + 63) / 64));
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
  trained_ = training;
  const Coefficients k = coefficients(gamma, beta, running_mean, running_var, Tensor(), Tensor(), training);
  if (training && per_channel_) return apply(rec, false, x, x, y, x, k, 0.0f);
  if (training) {
    Tensor mean = stats_.slice(0, 1).reshape(c), var = stats_.slice(1, 2).reshape(c);
    channel_moments(rec, x.reshape({shape_[0], shape_[1], -1}), mean, var);
  }
  stats(rec, training ? 0 : 1, k, 0.0f);
  apply(rec, false, x, x, y, x, k, 0.0f);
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
  const Tensor& saved = act_ == Act::Identity ? x : y;
  const Coefficients k = coefficients(Tensor(), Tensor(), Tensor(), Tensor(), dgamma, dbeta, false);
  const float acc = accumulate ? 1.0f : 0.0f;
  if (trained_ && per_channel_) return apply(rec, true, x, gy, gx, saved, k, acc);
  Tensor s0 = stats_.slice(5, 6).reshape(c), s1 = stats_.slice(6, 7).reshape(c), mean = stats_.slice(0, 1).reshape(c);
  const Shape ncs{shape_[0], shape_[1], -1};
  channel_dot(rec, x.reshape(ncs), gy.reshape(ncs), mean, s0, s1, 1.0f, act_, act_ == Act::Identity ? Tensor() : y.reshape(ncs), act_param_);
  stats(rec, 2, k, acc);
  apply(rec, true, x, gy, gx, saved, k, acc);
}

void BatchNorm::apply(Recorder& rec, bool backward, const Tensor& x, const Tensor& g, const Tensor& out, const Tensor& y,
                      const Coefficients& k, float accumulate) const {
  Context& ctx = rec.context();
  const bool per_channel = trained_ && per_channel_;
  const Shape ncs{shape_[0], shape_[1], -1};
  const Tensor yr = y.reshape(ncs);
  ChannelOperands in = channel_operands(x.reshape(ncs), backward ? &g : nullptr, backward && act_ != Act::Identity ? &yr : nullptr, act_param_);
  AlignedArg st4 = texel_arg(stats_, BindingKind::TexelScalar), ao = aligned_arg(out, Access::Write);
  const bool v4 = in.vec4 && vec4_fits(0, {ao});  // the shader masks the texels planes share
  const int64_t count = shape_numel(shape_) / channels();
  struct {
    ChannelSpan span;
    Bindings bn;
    float n, inv_n, eps, momentum, accumulate;
    int32_t st4_off, o_off;
  } p{in.span, k.offsets, float(count), 1.0f / float(count), eps_, momentum_, accumulate,
      int32_t(st4.offset), int32_t(ao.offset)};
  in.kinds.insert(in.kinds.end(), {BindingKind::TexelScalar, BindingKind::Storage});
  in.kinds.insert(in.kinds.end(), k.args.size(), BindingKind::Storage);
  in.args.insert(in.args.end(), {st4.arg, ao.arg});
  in.args.insert(in.args.end(), k.args.begin(), k.args.end());
  const uint32_t local = per_channel ? channel_local(ctx) : kApplyLocal;
  const bool whole = v4 && in.span.spatial % 4 == 0;
  const std::string name = std::string("batchnorm_") + act_name(act_) + (backward ? (trained_ ? "_backward_train" : "_backward_eval") : "_forward") +
                           (per_channel ? "_per_channel" : "") + (whole ? "_vec4_whole" : v4 ? "_vec4" : "");
  const auto& pl = pipeline(ctx, "batchnorm_apply", name, in.kinds,
                            {local, uint32_t(act_), backward ? 1u : 0u, trained_ ? 1u : 0u, v4 ? 1u : 0u, per_channel ? 1u : 0u, whole ? 1u : 0u}, sizeof p);
  if (per_channel) return rec.dispatch(pl, in.args, &p, sizeof p, uint32_t(channels()));
  // x: the texels (elements) of a plane, as many as the plane that straddles the most; y:
  // channels; z: samples (the constructor checked that these fit).
  const int64_t spatial = in.span.spatial, per_plane = !v4 ? spatial : spatial % 4 ? (spatial + 6) / 4 : spatial / 4;
  rec.dispatch(pl, in.args, &p, sizeof p, uint32_t((per_plane + kApplyLocal - 1) / kApplyLocal), uint32_t(channels()), uint32_t(shape_[0]));
}

}  // namespace nvs::kernels
