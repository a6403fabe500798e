#pragma once
// nn.MaxPool2d / nn.MaxPool3d with the same kernel, stride and padding on every spatial axis
// (stride 0: the kernel size, PyTorch's default), over kernels::MaxPool.
#include "kernels/pool.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::model {

class MaxPool : public Layer {
 public:
  MaxPool(Context& ctx, const Shape& input, int kernel, int stride = 0, int padding = 0);

  const Shape& output_shape() const override { return pool_.output_shape(); }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  const kernels::MaxPool& kernel() const { return pool_; }
  int kernel_size() const { return kernel_; }
  int stride() const { return stride_; }
  int padding() const { return padding_; }

 private:
  int kernel_, stride_, padding_;
  kernels::MaxPool pool_;
  Tensor y_, gx_;
  bool forwarded_ = false;  // the backward needs the argmax of a forward
};

}  // namespace nvs::model
