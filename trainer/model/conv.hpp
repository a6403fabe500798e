#pragma once
// nn.Conv2d, nn.Conv3d and nn.ConvTranspose3d as one layer over kernels::Conv: the spec says
// which (ConvSpec::transposed). Weights in PyTorch's layouts: Cout x Cin x k.. for a
// convolution, Cin x Cout x k.. transposed; the optional bias has Cout entries. Kaiming-normal
// weights (fan_in = numel / size(0), as torch.nn.init computes it for both), zero bias.
#include "kernels/conv.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::model {

class Conv : public Layer {
 public:
  // input_grad = false leaves out dL/dx (and its pass): for a first layer on images.
  Conv(Context& ctx, const Shape& input, const kernels::ConvSpec& spec, int64_t out_channels, bool bias = true,
       bool input_grad = true);

  const Shape& output_shape() const override { return conv_.output_shape(); }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  void collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) override;

  Parameter& weight() { return weight_; }
  Parameter& bias() { return bias_; }  // value undefined without a bias
  const kernels::Conv& kernel() const { return conv_; }

 private:
  kernels::Conv conv_;
  Parameter weight_, bias_;
  Tensor y_, gx_, x_;
};

}  // namespace nvs::model
