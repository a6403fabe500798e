#include "encoder.hpp"

#include "engine/error.hpp"
#include "trainer/model/activation.hpp"
#include "trainer/model/batchnorm.hpp"
#include "trainer/model/conv.hpp"
#include "trainer/model/pool.hpp"

namespace nvs::model {

using kernels::Act;
using kernels::ConvSpec;

Encoder::Encoder(Context& ctx, const Shape& input, const TrunkConfig& trunk) : Sequential(ctx, input) {
  if (input.size() != 4 || input[1] != 3) throw Error("Encoder: input " + shape_string(input) + ", expected N x 3 x H x W");
  Sequential& vgg = add_named<Sequential>("vgg");
  bool first = true;
  for (const TrunkStage& s : trunk.stages) {
    for (int64_t c : s.channels) {
      vgg.add<Conv>(ConvSpec::conv2d(3, 1, 1), c, /*bias=*/true, /*input_grad=*/!first);
      if (s.batch_norm) vgg.add<BatchNorm>(s.activation);
      else vgg.add<Activation>(s.activation);
      first = false;
    }
    if (s.pool) vgg.add<MaxPool>(2);
  }
  Sequential& l1 = add_named<Sequential>("layer1");
  l1.add<Conv>(ConvSpec::conv2d(3, 1, trunk.head_padding), trunk.head_channels);
  l1.add<BatchNorm>(Act::Elu);
  Sequential& l2 = add_named<Sequential>("layer2");
  l2.add<Conv>(ConvSpec::conv2d(3, 1, trunk.head_padding), trunk.head_channels);
  l2.add<BatchNorm>(Act::Elu);
  l2.add<MaxPool>(trunk.head_pool);
  Sequential& l3 = add_named<Sequential>("layer3");
  l3.add<Conv>(ConvSpec::conv2d(1), trunk.encoder_channels);
  l3.add<BatchNorm>(Act::Elu);
  const Shape& out = output_shape();
  if (out[2] != 8 || out[3] != 8) throw Error("Encoder: a " + shape_string(input) + " input ends at " + shape_string(out) + ", not C x 8 x 8");
}

}  // namespace nvs::model
