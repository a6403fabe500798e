#include "decoder.hpp"

#include "engine/error.hpp"
#include "kernels/activation.hpp"
#include "kernels/elementwise.hpp"
#include "trainer/model/batchnorm.hpp"
#include "trainer/model/conv.hpp"
#include "trainer/model/activation.hpp"

namespace nvs::model {

namespace {

Shape as_cube(const Shape& features) {
  if (features.size() != 4 || (features[1] * features[2] * features[3]) % 8)
    throw Error("Decoder: features " + shape_string(features) + " do not view as C x 2 x 2 x 2");
  return {features[1] * features[2] * features[3] / 8, 2, 2, 2};
}

}  // namespace

Decoder::Decoder(Context& ctx, const Shape& input, const std::vector<int64_t>& channels)
    : view_(ctx, input, as_cube(input)), up_(ctx, view_.output_shape()) {
  if (channels.size() != 4) throw Error("Decoder: four transposed convolutions expected, " + std::to_string(channels.size()) + " given");
  for (size_t i = 0; i < channels.size(); ++i) {
    Sequential& l = up_.add_named<Sequential>("layer" + std::to_string(i + 1));
    l.add<Conv>(kernels::ConvSpec::conv_transpose3d(4, 2, 1), channels[i], /*bias=*/false);
    l.add<BatchNorm>(kernels::Act::Relu);
  }
  layer5_ = std::make_unique<Sequential>(ctx, up_.output_shape());
  layer5_->add<Conv>(kernels::ConvSpec::conv_transpose3d(1), 1, /*bias=*/false);
  layer5_->add<Activation>(kernels::Act::Sigmoid);
  add_part("", up_);  // its children are layer1 .. layer4
  add_part("layer5.", *layer5_);
  const Shape& map = up_.output_shape();
  raw_shape_ = map;
  raw_shape_[1] += 1;
  raw_ = Tensor::empty(ctx, raw_shape_);
  g_map_ = Tensor::empty(ctx, map);
  g_coarse_ = Tensor::empty(ctx, layer5_->output_shape());
  g_sum_ = Tensor::empty(ctx, map);
}

std::string Decoder::describe() const { return "Decoder(" + shape_string(view_.output_shape()) + " -> " + shape_string(raw_shape_) + ")"; }

const Tensor& Decoder::forward(Recorder& rec, const Tensor& x) {
  const Tensor& map = up_.forward(rec, view_.forward(rec, x));
  coarse_ = layer5_->forward(rec, map);
  kernels::concat_channels(rec, {map, coarse_}, raw_);
  return raw_;
}

const Tensor& Decoder::backward(Recorder& rec, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, raw_shape_);
  kernels::slice_channels(rec, gy, 0, g_map_);
  kernels::slice_channels(rec, gy, raw_shape_[1] - 1, g_coarse_);
  // The map feeds both the raw features and layer5: its gradient is the sum of the two.
  kernels::add(rec, g_map_, layer5_->backward(rec, g_coarse_), g_sum_);
  return view_.backward(rec, up_.backward(rec, g_sum_));
}

}  // namespace nvs::model
