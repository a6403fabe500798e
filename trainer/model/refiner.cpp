#include "refiner.hpp"

#include "engine/error.hpp"
#include "kernels/activation.hpp"
#include "kernels/elementwise.hpp"
#include "trainer/model/activation.hpp"
#include "trainer/model/batchnorm.hpp"
#include "trainer/model/conv.hpp"
#include "trainer/model/linear.hpp"
#include "trainer/model/pool.hpp"

namespace nvs::model {

using kernels::Act;
using kernels::ConvSpec;

Refiner::Refiner(Context& ctx, const Shape& input, const std::vector<int64_t>& channels, int64_t hidden) : shape_(input) {
  if (input.size() != 5 || input[1] != 1 || input[2] != 32 || input[3] != 32 || input[4] != 32)
    throw Error("Refiner: input " + shape_string(input) + ", expected P x 1 x 32 x 32 x 32");
  if (channels.size() != 3 || hidden < 1) throw Error("Refiner: three down-stage widths and a positive bottleneck width expected");
  Shape at = input;
  auto next = [&](int i) -> Sequential& {
    layers_[size_t(i - 1)] = std::make_unique<Sequential>(ctx, at);
    add_part("layer" + std::to_string(i) + ".", *layers_[size_t(i - 1)]);
    return *layers_[size_t(i - 1)];
  };
  for (int i = 1; i <= 3; ++i) {
    Sequential& l = next(i);
    l.add<Conv>(ConvSpec::conv3d(4, 1, 2), channels[size_t(i - 1)]);
    l.add<BatchNorm>(Act::LeakyRelu, 0.2f);
    l.add<MaxPool>(2);
    at = l.output_shape();
  }
  const Shape cube = at;  // P x C x 4 x 4 x 4
  flat_ = std::make_unique<View>(ctx, cube, Shape{shape_numel(cube) / cube[0]});
  at = flat_->output_shape();
  Sequential& l4 = next(4);
  l4.add<Linear>(hidden);
  l4.add<Activation>(Act::Relu);
  at = l4.output_shape();
  Sequential& l5 = next(5);
  l5.add<Linear>(flat_->output_shape()[1]);
  l5.add<Activation>(Act::Relu);
  cube_ = std::make_unique<View>(ctx, l5.output_shape(), Shape(cube.begin() + 1, cube.end()));
  at = cube;
  for (int i = 6; i <= 7; ++i) {
    Sequential& l = next(i);
    l.add<Conv>(ConvSpec::conv_transpose3d(4, 2, 1), channels[size_t(7 - i)], /*bias=*/false);
    l.add<BatchNorm>(Act::Relu);
    at = l.output_shape();
  }
  Sequential& l8 = next(8);
  l8.add<Conv>(ConvSpec::conv_transpose3d(4, 2, 1), 1, /*bias=*/false);
  l8.add<Activation>(Act::Sigmoid);
  if (l8.output_shape() != input) throw Error("Refiner: the up path ends at " + shape_string(l8.output_shape()) + ", not " + shape_string(input));

  v4r_ = Tensor::empty(ctx, cube);
  v8r_ = Tensor::empty(ctx, layer(2).output_shape());
  v16r_ = Tensor::empty(ctx, layer(1).output_shape());
  out_ = Tensor::empty(ctx, input);
  g_half_ = Tensor::empty(ctx, input);
  g4_ = Tensor::empty(ctx, cube);
  g8_ = Tensor::empty(ctx, layer(2).output_shape());
  g16_ = Tensor::empty(ctx, layer(1).output_shape());
  gx_ = Tensor::empty(ctx, input);
}

std::string Refiner::describe() const { return "Refiner(" + shape_string(shape_) + ")"; }

const Tensor& Refiner::forward(Recorder& rec, const Tensor& x) {
  check_shape(*this, "forward", "input", x, shape_);
  const Tensor& v16l = layer(1).forward(rec, x);
  const Tensor& v8l = layer(2).forward(rec, v16l);
  const Tensor& v4l = layer(3).forward(rec, v8l);
  const Tensor& f = cube_->forward(rec, layer(5).forward(rec, layer(4).forward(rec, flat_->forward(rec, v4l))));
  kernels::add(rec, v4l, f, v4r_);
  kernels::add(rec, v8l, layer(6).forward(rec, v4r_), v8r_);
  kernels::add(rec, v16l, layer(7).forward(rec, v8r_), v16r_);
  kernels::add(rec, x, layer(8).forward(rec, v16r_), out_);
  kernels::scale(rec, 0.5f, out_, out_);
  return out_;
}

const Tensor& Refiner::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, shape_);
  kernels::scale(rec, 0.5f, gy, g_half_);  // reaches both the input and layer8
  const Tensor& g_v16r = layer(8).backward(rec, g_half_);
  const Tensor& g_v8r = layer(7).backward(rec, g_v16r);
  const Tensor& g_v4r = layer(6).backward(rec, g_v8r);
  // v4l feeds v4r directly and through the bottleneck.
  kernels::add(rec, g_v4r, flat_->backward(rec, layer(4).backward(rec, layer(5).backward(rec, cube_->backward(rec, g_v4r)))), g4_);
  kernels::add(rec, g_v8r, layer(3).backward(rec, g4_), g8_);
  kernels::add(rec, g_v16r, layer(2).backward(rec, g8_), g16_);
  kernels::add(rec, g_half_, layer(1).backward(rec, g16_), gx_);
  return gx_;
}

}  // namespace nvs::model
