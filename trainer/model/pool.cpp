#include "pool.hpp"

#include "engine/error.hpp"

namespace nvs::model {

namespace {

std::string type_name(const Shape& input) {
  return input.size() == 4 || input.size() == 5 ? "MaxPool" + std::to_string(input.size() - 2) + "d" : "MaxPool";
}

kernels::MaxPool plan(Context& ctx, const Shape& input, int kernel, int stride, int padding) {
  if (input.size() != 4 && input.size() != 5)
    throw Error("MaxPool: needs N x C x H x W or N x C x D x H x W input, got " + shape_string(input));
  return plan_for(type_name(input), [&] {
    return kernels::MaxPool(ctx, input, {kernel, kernel, kernel}, {stride, stride, stride}, {padding, padding, padding});
  });
}

}  // namespace

MaxPool::MaxPool(Context& ctx, const Shape& input, int kernel, int stride, int padding)
    : kernel_(kernel), stride_(stride == 0 ? kernel : stride), padding_(padding), pool_(plan(ctx, input, kernel, stride, padding)) {
  y_ = Tensor::empty(ctx, pool_.output_shape());
  gx_ = Tensor::empty(ctx, input);
}

std::string MaxPool::describe() const {
  return type_name(pool_.input_shape()) + "(k" + std::to_string(kernel_) + " s" + std::to_string(stride_) + " p" +
         std::to_string(padding_) + ") on " + shape_string(pool_.input_shape());
}

const Tensor& MaxPool::forward(Recorder& rec, const Tensor& x) {
  check_shape(*this, "forward", "input", x, pool_.input_shape());
  pool_.forward(rec, x, y_);
  forwarded_ = true;
  return y_;
}

const Tensor& MaxPool::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, output_shape());
  if (!forwarded_) throw Error(describe() + " backward: no forward recorded");
  pool_.backward(rec, gy, gx_);
  return gx_;
}

}  // namespace nvs::model
