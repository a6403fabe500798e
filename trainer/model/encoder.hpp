#pragma once
// The image encoder shared by NVS-Net and the reconstructor (DESIGN.md section 5, config.hpp's
// TrunkConfig): a VGG-like trunk named as torchvision's vgg16_bn.features, then Pix2Vox-A's head
// to encoder_channels x 8 x 8. state_dict keys: vgg.0.weight ..., layer1.*, layer2.*, layer3.*,
// as Pix2Vox's Encoder (models/encoder.py).
#include "trainer/model/config.hpp"
#include "trainer/model/sequential.hpp"

namespace nvs::model {

class Encoder : public Sequential {
 public:
  // input: N x 3 x H x W; the first convolution computes no input gradient (images).
  Encoder(Context& ctx, const Shape& input, const TrunkConfig& trunk);
};

}  // namespace nvs::model
