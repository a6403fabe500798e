#pragma once
// NVS-Net's head on the encoder's features of the base view (DESIGN.md section 5): conv3 s2 p1
// to channels x 4 x 4 + BatchNorm2d + ELU, flatten, Linear to hidden + ELU, Linear to one logit per
// candidate view (the softmax over them is p). state_dict keys layer1.0.*, layer2.0.*, layer3.0.*.
#include <memory>

#include "trainer/model/composite.hpp"
#include "trainer/model/sequential.hpp"
#include "trainer/model/view.hpp"

namespace nvs::model {

// NVS-Net's prefix among the model's state_dict keys (NvsModel, NextViewNet).
inline constexpr const char* kNvsNetPrefix = "nvs_net.";

class NvsHead : public Composite {
 public:
  // input: B x C x 8 x 8.
  NvsHead(Context& ctx, const Shape& input, int64_t channels, int64_t hidden, int64_t views);

  const Shape& output_shape() const override { return layer3_->output_shape(); }
  std::string describe() const override { return "NvsHead(" + shape_string(in_) + " -> " + shape_string(output_shape()) + ")"; }
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;

 private:
  Shape in_;
  std::unique_ptr<Sequential> layer1_, layer2_, layer3_;
  std::unique_ptr<View> flat_;
};

}  // namespace nvs::model
