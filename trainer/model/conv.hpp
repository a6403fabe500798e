#pragma once
// nn.Conv2d, nn.Conv3d and nn.ConvTranspose3d as one layer over kernels::Conv: the spec says
// which (ConvSpec::transposed). Weights in PyTorch's layouts: Cout x Cin x k.. for a
// convolution, Cin x Cout x k.. transposed; the optional bias has Cout entries. Kaiming-normal
// weights (fan_in = numel / size(0), as torch.nn.init computes it for both), zero bias.
//
// A batch whose passes would bind a buffer past the device's maxStorageBufferRange (128 MiB on
// lavapipe: the convolution core's laid-out copies of a 3-D batch grow fast) runs as equal
// chunks of the batch, one plan for the chunk's shape; the weight gradient adds up over them.
#include "kernels/conv.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::model {

class Conv : public Layer {
 public:
  // input_grad = false leaves out dL/dx (and its pass): for a first layer on images.
  // binding_limit: the largest buffer a chunk may bind (0: the device's maxStorageBufferRange).
  Conv(Context& ctx, const Shape& input, const kernels::ConvSpec& spec, int64_t out_channels, bool bias = true,
       bool input_grad = true, uint64_t binding_limit = 0);

  const Shape& output_shape() const override { return out_shape_; }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  void collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) override;

  Parameter& weight() { return weight_; }
  Parameter& bias() { return bias_; }  // value undefined without a bias
  const kernels::Conv& kernel() const { return conv_; }  // planned for one chunk
  int64_t chunks() const { return chunks_; }

 private:
  Shape in_shape_, out_shape_;
  int64_t chunks_ = 1, chunk_ = 0;  // the batch runs as chunks_ pieces of chunk_ samples
  kernels::Conv conv_;
  Parameter weight_, bias_;
  Tensor y_, gx_, x_;
};

}  // namespace nvs::model
