#include "nvs_head.hpp"

#include "engine/error.hpp"
#include "trainer/model/activation.hpp"
#include "trainer/model/batchnorm.hpp"
#include "trainer/model/conv.hpp"
#include "trainer/model/linear.hpp"

namespace nvs::model {

using kernels::Act;

NvsHead::NvsHead(Context& ctx, const Shape& input, int64_t channels, int64_t hidden, int64_t views) : in_(input) {
  if (input.size() != 4 || input[2] != 8 || input[3] != 8) throw Error("NvsHead: input " + shape_string(input) + ", expected B x C x 8 x 8");
  layer1_ = std::make_unique<Sequential>(ctx, input);
  layer1_->add<Conv>(kernels::ConvSpec::conv2d(3, 2, 1), channels);
  layer1_->add<BatchNorm>(Act::Elu);
  flat_ = std::make_unique<View>(ctx, layer1_->output_shape(), Shape{channels * 16});
  layer2_ = std::make_unique<Sequential>(ctx, flat_->output_shape());
  layer2_->add<Linear>(hidden);
  layer2_->add<Activation>(Act::Elu);
  layer3_ = std::make_unique<Sequential>(ctx, layer2_->output_shape());
  layer3_->add<Linear>(views);
  add_part("layer1.", *layer1_);
  add_part("layer2.", *layer2_);
  add_part("layer3.", *layer3_);
}

const Tensor& NvsHead::forward(Recorder& rec, const Tensor& x) {
  return layer3_->forward(rec, layer2_->forward(rec, flat_->forward(rec, layer1_->forward(rec, x))));
}

const Tensor& NvsHead::backward(Recorder& rec, const Tensor& gy) {
  return layer1_->backward(rec, flat_->backward(rec, layer2_->backward(rec, layer3_->backward(rec, gy))));
}

}  // namespace nvs::model
