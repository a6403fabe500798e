#include "conv.hpp"

#include "engine/error.hpp"

namespace nvs::model {

namespace {

std::string type_name(const kernels::ConvSpec& spec) {
  return std::string(spec.transposed ? "ConvTranspose" : "Conv") + std::to_string(spec.dims) + "d";
}

// The kernel's plan; its errors already name the shapes, so they only gain the layer's type.
kernels::Conv plan(Context& ctx, const Shape& input, const kernels::ConvSpec& spec, int64_t out_channels) {
  try {
    return kernels::Conv(ctx, spec, input, out_channels);
  } catch (const VulkanError&) {
    throw;
  } catch (const Error& e) {
    throw Error(type_name(spec) + ": " + e.what());
  }
}

}  // namespace

Conv::Conv(Context& ctx, const Shape& input, const kernels::ConvSpec& spec, int64_t out_channels, bool bias, bool input_grad)
    : conv_(plan(ctx, input, spec, out_channels)) {
  const Shape& ws = conv_.weight_shape();
  weight_ = make_parameter(ctx, ws, {Init::KaimingNormal, 0.0f, shape_numel(ws) / ws[0]});
  if (bias) bias_ = make_parameter(ctx, {out_channels}, {Init::Zeros});
  y_ = Tensor::empty(ctx, conv_.output_shape());
  if (input_grad) gx_ = Tensor::empty(ctx, input);
}

std::string Conv::describe() const {
  const kernels::ConvSpec& spec = conv_.spec();
  const std::string geometry = spec.describe();  // "conv3d k3 s1 p1 d1": the part after the op
  const Shape& in = conv_.input_shape();
  return type_name(spec) + "(" + std::to_string(in[1]) + ", " + std::to_string(output_shape()[1]) + ", " +
         geometry.substr(geometry.find(' ') + 1) + (bias_.value.defined() ? "" : ", no bias") + ") on " + shape_string(in);
}

const Tensor& Conv::forward(Recorder& rec, const Tensor& x) {
  check_shape(*this, "forward", "input", x, conv_.input_shape());
  x_ = x;
  conv_.forward(rec, x, weight_.value, bias_.value, y_);
  return y_;
}

const Tensor& Conv::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, output_shape());
  if (!x_.defined()) throw Error(describe() + " backward: no forward recorded");
  if (needs_weight_pass(weight_, bias_))
    conv_.backward_weight(rec, x_, gy, weight_.grad, bias_.grad, /*accumulate=*/true);
  if (gx_.defined()) conv_.backward_data(rec, gy, weight_.value, gx_);
  return gx_;
}

void Conv::collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>&) {
  collect_weight_and_bias(prefix, weight_, bias_, params);
}

}  // namespace nvs::model
