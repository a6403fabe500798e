#pragma once
// Element-wise activations (forward and backward in one shader, shaders/pointwise.comp),
// channel concatenation and slicing (backward of each other), with PyTorch's semantics.
#include <vector>

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

// Codes shared with shaders/activation.glsl.
enum class Act { Identity = 0, Relu = 1, LeakyRelu = 2, Elu = 3, Sigmoid = 4, Clamp01 = 5 };
const char* act_name(Act a);
// The parameter each activation takes: LeakyReLU's slope (DESIGN.md: 0.2), ELU's alpha (1).
float act_default_param(Act a);

// y = act(x); y may alias x.
void activation_forward(Recorder& rec, Act a, const Tensor& x, const Tensor& y, float param);
// gx = gy * act'(.), from the forward's output y (from its input x for Clamp01); gx may alias gy.
void activation_backward(Recorder& rec, Act a, const Tensor& saved, const Tensor& gy, const Tensor& gx, float param);
// y = s * x.
void scale(Recorder& rec, float s, const Tensor& x, const Tensor& y);

// out = the inputs side by side along axis 1 (channels); all other axes equal.
void concat_channels(Recorder& rec, const std::vector<Tensor>& inputs, const Tensor& out);
// out = channels [begin, begin + out.size(1)) of x.
void slice_channels(Recorder& rec, const Tensor& x, int64_t begin, const Tensor& out);

}  // namespace nvs::kernels
