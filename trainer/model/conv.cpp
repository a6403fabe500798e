#include "conv.hpp"

#include <algorithm>

#include "engine/context.hpp"
#include "engine/error.hpp"

namespace nvs::model {

namespace {

std::string type_name(const kernels::ConvSpec& spec) {
  return std::string(spec.transposed ? "ConvTranspose" : "Conv") + std::to_string(spec.dims) + "d";
}

// The kernel's plan; its errors already name the shapes, so they only gain the layer's type.
kernels::Conv plan(Context& ctx, const Shape& input, const kernels::ConvSpec& spec, int64_t out_channels) {
  return plan_for(type_name(spec), [&] { return kernels::Conv(ctx, spec, input, out_channels); });
}

Shape with_batch(Shape s, int64_t n) {
  if (!s.empty()) s[0] = n;  // an empty shape is refused by the plan, naming it
  return s;
}

// The most samples per chunk, dividing the batch, whose plan binds nothing past the device's
// limit: the one-sample plan's largest binding bounds what each sample adds.
int64_t chunk_size(Context& ctx, const Shape& input, const kernels::ConvSpec& spec, int64_t out_channels, uint64_t limit) {
  const int64_t n = input.empty() ? 1 : input[0];
  if (n <= 1) return 1;
  uint64_t one = 0;
  try {
    one = plan(ctx, with_batch(input, 1), spec, out_channels).largest_binding_bytes();
  } catch (const VulkanError&) {
    throw;
  } catch (const Error&) {
    plan(ctx, input, spec, out_channels);  // the same refusal, naming the shape the caller gave
    throw;
  }
  int64_t c = std::clamp<int64_t>(int64_t(limit / std::max<uint64_t>(one, 1)), 1, n);
  while (n % c) --c;
  return c;
}

}  // namespace

Conv::Conv(Context& ctx, const Shape& input, const kernels::ConvSpec& spec, int64_t out_channels, bool bias, bool input_grad,
           uint64_t binding_limit)
    : in_shape_(input),
      chunk_(chunk_size(ctx, input, spec, out_channels, binding_limit ? binding_limit : ctx.profile().max_storage_buffer_range)),
      conv_(plan(ctx, with_batch(input, chunk_), spec, out_channels)) {
  chunks_ = input[0] / chunk_;
  out_shape_ = with_batch(conv_.output_shape(), input[0]);
  const Shape& ws = conv_.weight_shape();
  weight_ = make_parameter(ctx, ws, {Init::KaimingNormal, 0.0f, shape_numel(ws) / ws[0]});
  if (bias) bias_ = make_parameter(ctx, {out_channels}, {Init::Zeros});
  y_ = Tensor::empty(ctx, out_shape_);
  if (input_grad) gx_ = Tensor::empty(ctx, input);
}

std::string Conv::describe() const {
  const kernels::ConvSpec& spec = conv_.spec();
  const std::string geometry = spec.describe();  // "conv3d k3 s1 p1 d1": the part after the op
  const Shape& in = in_shape_;
  return type_name(spec) + "(" + std::to_string(in[1]) + ", " + std::to_string(output_shape()[1]) + ", " +
         geometry.substr(geometry.find(' ') + 1) + (bias_.value.defined() ? "" : ", no bias") + ") on " + shape_string(in);
}

const Tensor& Conv::forward(Recorder& rec, const Tensor& x) {
  check_shape(*this, "forward", "input", x, in_shape_);
  x_ = x;
  for (int64_t k = 0; k < chunks_; ++k)
    conv_.forward(rec, x.slice(k * chunk_, (k + 1) * chunk_), weight_.value, bias_.value, y_.slice(k * chunk_, (k + 1) * chunk_));
  return y_;
}

const Tensor& Conv::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, output_shape());
  if (!x_.defined()) throw Error(describe() + " backward: no forward recorded");
  // Data pass first: the weight pass then finds its operand laid out already, by the forward
  // (a convolution's x) or by the data pass (a transposed convolution's gy), when the batch
  // ran as one chunk. The layer's input and gy are not written in between.
  for (int64_t k = 0; k < chunks_; ++k) {
    const Tensor gyk = gy.slice(k * chunk_, (k + 1) * chunk_);
    if (gx_.defined()) conv_.backward_data(rec, gyk, weight_.value, gx_.slice(k * chunk_, (k + 1) * chunk_));
    if (needs_weight_pass(weight_, bias_))
      conv_.backward_weight(rec, x_.slice(k * chunk_, (k + 1) * chunk_), gyk, weight_.grad, bias_.grad, /*accumulate=*/true,
                            /*unchanged=*/true);
  }
  return gx_;
}

void Conv::collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>&) {
  collect_weight_and_bias(prefix, weight_, bias_, params);
}

}  // namespace nvs::model
