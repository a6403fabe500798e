#pragma once
// Max pooling 2-D and 3-D (kernel, stride, padding; PyTorch's floor output size), the argmax
// of each window kept for the backward. Planned per input shape.
#include <array>

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

class MaxPool {
 public:
  // kernel / stride / padding per spatial axis (z, y, x; z ignored for 4-D input);
  // stride 0 means stride = kernel, as PyTorch's default.
  MaxPool(Context& ctx, const Shape& input, std::array<int, 3> kernel, std::array<int, 3> stride = {0, 0, 0},
          std::array<int, 3> padding = {0, 0, 0});
  const Shape& input_shape() const { return in_; }
  const Shape& output_shape() const { return out_; }
  void forward(Recorder& rec, const Tensor& x, const Tensor& y) const;   // keeps the argmax
  void backward(Recorder& rec, const Tensor& gy, const Tensor& gx) const;  // of the last forward

 private:
  void record(Recorder& rec, bool backward, const Tensor& src, const Tensor& dst) const;
  Shape in_, out_;
  std::array<int64_t, 3> id_{1, 1, 1}, od_{1, 1, 1}, k_{1, 1, 1}, s_{1, 1, 1}, p_{0, 0, 0};
  Tensor argmax_;
};

}  // namespace nvs::kernels
