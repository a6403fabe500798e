#include "layer.hpp"

#include <cstdio>

#include "engine/error.hpp"

namespace nvs::model {

void check_shape(const Layer& layer, const char* pass, const char* what, const Tensor& t, const Shape& want) {
  if (!t.defined()) throw Error(layer.describe() + " " + pass + ": " + what + " is undefined");
  if (t.shape() != want)
    throw Error(layer.describe() + " " + pass + ": " + what + " is " + shape_string(t.shape()) + ", expected " + shape_string(want));
}

Parameter make_parameter(Context& ctx, const Shape& shape, Init init) {
  return {"", Tensor::empty(ctx, shape), Tensor::empty(ctx, shape), true, init};
}

Parameter make_buffer(Context& ctx, const Shape& shape, Init init) { return {"", Tensor::empty(ctx, shape), Tensor(), false, init}; }

void collect_weight_and_bias(const std::string& prefix, Parameter& weight, Parameter& bias, std::vector<Parameter*>& params) {
  weight.name = prefix + "weight";
  params.push_back(&weight);
  if (bias.value.defined()) {
    bias.name = prefix + "bias";
    params.push_back(&bias);
  }
}

std::string act_string(kernels::Act act, float param) {
  if (act != kernels::Act::LeakyRelu && act != kernels::Act::Elu) return kernels::act_name(act);
  char s[32];
  std::snprintf(s, sizeof s, "%g", double(param));
  return std::string(kernels::act_name(act)) + "(" + s + ")";
}

}  // namespace nvs::model
