#pragma once
// Pix2Vox's decoder (models/decoder.py), one pass over every view of the batch: the encoder's
// features viewed as C0 x 2^3, four ConvTranspose3d k4 s2 p1 (no bias) + BatchNorm3d + ReLU to
// 32^3, then ConvTranspose3d k1 (no bias) + sigmoid: the coarse volume. Its output is the raw
// feature of the fusion, cat(layer4's map, coarse volume): (channels.back() + 1) x 32^3.
// state_dict keys: layer1.0.weight, layer1.1.{weight,bias,running_mean,running_var}, ...,
// layer5.0.weight.
#include <memory>
#include <vector>

#include "trainer/model/composite.hpp"
#include "trainer/model/sequential.hpp"
#include "trainer/model/view.hpp"

namespace nvs::model {

class Decoder : public Composite {
 public:
  // input: N x C x H x W encoder features with C H W divisible by 8; channels: the four
  // transposed convolutions' outputs (Pix2Vox-A: 512, 128, 32, 8).
  Decoder(Context& ctx, const Shape& input, const std::vector<int64_t>& channels);

  const Shape& output_shape() const override { return raw_shape_; }
  std::string describe() const override;
  // Returns the raw features; coarse() is their last channel's volume on its own.
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  // gy: dL/d(raw features), the coarse channel holding everything that reached the coarse
  // volume (the fusion's use of it included).
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;

  const Tensor& coarse() const { return coarse_; }  // of the last forward

 private:
  View view_;
  Sequential up_;      // layer1 .. layer4
  std::unique_ptr<Sequential> layer5_;  // to one channel, sigmoid (built on layer4's shape)
  Shape raw_shape_;
  Tensor raw_, coarse_, g_map_, g_coarse_, g_sum_;
};

}  // namespace nvs::model
