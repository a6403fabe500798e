#pragma once
// Pix2Vox's refiner (models/refiner.py): a 3-D U-Net over the fused 32^3 volume. Down: three
// Conv3d k4 p2 + BatchNorm3d + LeakyReLU(0.2) + MaxPool3d 2 (32 -> 16 -> 8 -> 4); a
// fully-connected bottleneck (Linear + ReLU twice); up: ConvTranspose3d k4 s2 p1 (no bias) +
// BatchNorm3d + ReLU twice and one to a single channel + sigmoid, each added to the skip from
// the same scale; the output is the mean of the input and the last stage.
//   v16l = layer1(v32l); v8l = layer2(v16l); v4l = layer3(v8l)
//   v4r = v4l + layer5(layer4(flat(v4l))); v8r = v8l + layer6(v4r); v16r = v16l + layer7(v8r)
//   out = (v32l + layer8(v16r)) * 0.5
// state_dict keys as PyTorch's: layer1.0.weight, layer1.0.bias, layer1.1.weight ... layer4.0.weight ...
#include <array>
#include <memory>
#include <vector>

#include "trainer/model/composite.hpp"
#include "trainer/model/sequential.hpp"
#include "trainer/model/view.hpp"

namespace nvs::model {

class Refiner : public Composite {
 public:
  // input: P x 1 x 32 x 32 x 32; channels: the three down stages (Pix2Vox: 32, 64, 128);
  // hidden: the bottleneck's width (Pix2Vox: 2048; its input and output are channels[2] * 4^3).
  Refiner(Context& ctx, const Shape& input, const std::vector<int64_t>& channels, int64_t hidden);

  const Shape& output_shape() const override { return shape_; }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  const Tensor& output() const { return out_; }  // of the last forward

 private:
  Sequential& layer(int i) { return *layers_[size_t(i - 1)]; }  // PyTorch's layer1 .. layer8

  Shape shape_;
  std::array<std::unique_ptr<Sequential>, 8> layers_;  // each built on the shape before it
  std::unique_ptr<View> flat_, cube_;                 // v4l as P x (C 4^3) for layer4, and back
  Tensor v4r_, v8r_, v16r_, out_;               // the sums of the skips
  Tensor g_half_, g4_, g8_, g16_, gx_;          // gradients at the skips' sources
};

}  // namespace nvs::model
