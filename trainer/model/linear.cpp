#include "linear.hpp"

#include "engine/error.hpp"

namespace nvs::model {

namespace {

kernels::Linear plan(Context& ctx, const Shape& input, int64_t out_features) {
  if (input.size() != 2 || input[0] <= 0 || input[1] <= 0 || out_features <= 0)
    throw Error("Linear: needs a batch x features input and out_features > 0, got input " + shape_string(input) + " and " +
                std::to_string(out_features) + " out_features");
  return kernels::Linear(ctx, input[0], input[1], out_features);
}

}  // namespace

Linear::Linear(Context& ctx, const Shape& input, int64_t out_features, bool bias, bool input_grad)
    : in_shape_(input), out_shape_{input.empty() ? 0 : input[0], out_features}, linear_(plan(ctx, input, out_features)) {
  weight_ = make_parameter(ctx, {out_features, input[1]}, {Init::Normal, 0.01f});
  if (bias) bias_ = make_parameter(ctx, {out_features}, {Init::Zeros});
  y_ = Tensor::empty(ctx, out_shape_);
  if (input_grad) gx_ = Tensor::empty(ctx, input);
}

std::string Linear::describe() const {
  return "Linear(" + std::to_string(in_shape_[1]) + ", " + std::to_string(out_shape_[1]) + (bias_.value.defined() ? "" : ", no bias") +
         ") on " + shape_string(in_shape_);
}

const Tensor& Linear::forward(Recorder& rec, const Tensor& x) {
  check_shape(*this, "forward", "input", x, in_shape_);
  x_ = x;
  linear_.forward(rec, x, weight_.value, bias_.value, y_);
  return y_;
}

const Tensor& Linear::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, out_shape_);
  if (!x_.defined()) throw Error(describe() + " backward: no forward recorded");
  if (needs_weight_pass(weight_, bias_))
    linear_.backward_weight(rec, x_, gy, weight_.grad, bias_.grad, /*accumulate=*/true);
  if (gx_.defined()) linear_.backward_data(rec, gy, weight_.value, gx_);
  return gx_;
}

void Linear::collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>&) {
  collect_weight_and_bias(prefix, weight_, bias_, params);
}

}  // namespace nvs::model
