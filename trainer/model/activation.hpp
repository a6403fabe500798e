#pragma once
// A standalone activation (nn.ReLU, nn.LeakyReLU, nn.ELU, nn.Sigmoid, and clamp to [0, 1] as
// nn.Hardtanh(0, 1)), for where no batch norm precedes it to fuse into (a conv's sigmoid, the
// fusion's final clamp). The backward works from the saved output (from the input for the
// clamp, whose output cannot tell a clamped value from an exact 0 or 1).
#include <optional>

#include "trainer/model/layer.hpp"

namespace nvs::model {

class Activation : public Layer {
 public:
  // param: LeakyReLU's slope or ELU's alpha, by default DESIGN.md's (0.2, 1).
  Activation(Context& ctx, const Shape& input, kernels::Act act, std::optional<float> param = std::nullopt);

  const Shape& output_shape() const override { return shape_; }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  kernels::Act act() const { return act_; }

 private:
  Shape shape_;
  kernels::Act act_;
  float param_;
  Tensor y_, gx_, x_;
};

}  // namespace nvs::model
