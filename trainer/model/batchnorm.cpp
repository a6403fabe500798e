#include "batchnorm.hpp"

#include "engine/error.hpp"

namespace nvs::model {

namespace {

std::string type_name(const Shape& input) {
  return input.size() >= 3 ? "BatchNorm" + std::to_string(input.size() - 2) + "d" : "BatchNorm";
}

kernels::BatchNorm plan(Context& ctx, const Shape& input, kernels::Act act, float act_param, float eps, float momentum) {
  return plan_for(type_name(input), [&] { return kernels::BatchNorm(ctx, input, act, act_param, eps, momentum); });
}

}  // namespace

BatchNorm::BatchNorm(Context& ctx, const Shape& input, kernels::Act act, std::optional<float> act_param, float eps, float momentum)
    : act_(act), act_param_(act_param.value_or(kernels::act_default_param(act))),
      bn_(plan(ctx, input, act, act_param_, eps, momentum)) {
  const Shape c{input[1]};
  weight_ = make_parameter(ctx, c, {Init::Ones});
  bias_ = make_parameter(ctx, c, {Init::Zeros});
  running_mean_ = make_buffer(ctx, c, {Init::Zeros});
  running_var_ = make_buffer(ctx, c, {Init::Ones});
  y_ = Tensor::empty(ctx, input);
  gx_ = Tensor::empty(ctx, input);
}

std::string BatchNorm::describe() const {
  std::string s = type_name(bn_.shape()) + "(" + std::to_string(bn_.channels()) + ")";
  if (act_ != kernels::Act::Identity) s += " + " + act_string(act_, act_param_);
  return s + " on " + shape_string(bn_.shape());
}

const Tensor& BatchNorm::forward(Recorder& rec, const Tensor& x) {
  check_shape(*this, "forward", "input", x, bn_.shape());
  x_ = x;
  bn_.forward(rec, x, weight_.value, bias_.value, running_mean_.value, running_var_.value, y_, training_);
  if (training_) ++batches_.value;
  return y_;
}

const Tensor& BatchNorm::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, bn_.shape());
  if (!x_.defined()) throw Error(describe() + " backward: no forward recorded");
  bn_.backward(rec, x_, y_, gy, gx_, weight_.grad, bias_.grad, /*accumulate=*/true);
  return gx_;
}

void BatchNorm::collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) {
  weight_.name = prefix + "weight";
  bias_.name = prefix + "bias";
  running_mean_.name = prefix + "running_mean";
  running_var_.name = prefix + "running_var";
  params.insert(params.end(), {&weight_, &bias_});
  buffers.insert(buffers.end(), {&running_mean_, &running_var_});
}

void BatchNorm::collect_counters(const std::string& prefix, std::vector<Counter*>& counters) {
  batches_.name = prefix + "num_batches_tracked";
  counters.push_back(&batches_);
}

}  // namespace nvs::model
