#include "activation.hpp"

#include "engine/error.hpp"

namespace nvs::model {

Activation::Activation(Context& ctx, const Shape& input, kernels::Act act, std::optional<float> param)
    : shape_(input), act_(act), param_(param.value_or(kernels::act_default_param(act))) {
  if (act == kernels::Act::Identity)
    throw Error("Activation: identity is not an activation (leave the layer out) on " + shape_string(input));
  y_ = Tensor::empty(ctx, input);
  gx_ = Tensor::empty(ctx, input);
}

std::string Activation::describe() const { return "Activation " + act_string(act_, param_) + " on " + shape_string(shape_); }

const Tensor& Activation::forward(Recorder& rec, const Tensor& x) {
  check_shape(*this, "forward", "input", x, shape_);
  x_ = x;
  kernels::activation_forward(rec, act_, x, y_, param_);
  return y_;
}

const Tensor& Activation::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, shape_);
  if (!x_.defined()) throw Error(describe() + " backward: no forward recorded");
  kernels::activation_backward(rec, act_, act_ == kernels::Act::Clamp01 ? x_ : y_, gy, gx_, param_);
  return gx_;
}

}  // namespace nvs::model
