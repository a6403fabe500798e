#pragma once
// nn.Linear: y = x W^T + b on N x in inputs, W out x in (PyTorch's layout), over
// kernels::Linear. Weight N(0, 0.01), bias 0 (Pix2Vox's initialisation).
#include "kernels/linear.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::model {

class Linear : public Layer {
 public:
  Linear(Context& ctx, const Shape& input, int64_t out_features, bool bias = true, bool input_grad = true);

  const Shape& output_shape() const override { return out_shape_; }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  void collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) override;

  const kernels::Linear& kernel() const { return linear_; }
  int64_t batch() const { return in_shape_[0]; }
  Parameter& weight() { return weight_; }
  Parameter& bias() { return bias_; }

 private:
  Shape in_shape_, out_shape_;
  kernels::Linear linear_;
  Parameter weight_, bias_;
  Tensor y_, gx_, x_;
};

}  // namespace nvs::model
