#pragma once
// Softmax along one axis (numerically stable) and its backward.
#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

void softmax_forward(Recorder& rec, const Tensor& x, const Tensor& y, int axis);
// gx = y (gy - sum_axis(gy y)), from the forward's output y.
void softmax_backward(Recorder& rec, const Tensor& y, const Tensor& gy, const Tensor& gx, int axis);

}  // namespace nvs::kernels
