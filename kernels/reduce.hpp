#pragma once
// Reductions over the batch and space of N x C x S tensors, in a fixed order (the same
// result on every run): per-channel sums (bias gradients, batch-norm statistics) and sums of
// stacked rows (split-K partials).
#include "engine/recorder.hpp"
#include "engine/tensor.hpp"
#include "kernels/activation.hpp"

namespace nvs::kernels {

// What shaders/channel_sums.glsl reads, for an N x C x S tensor a (trailing shape flattened into
// S) with b and y of its size beside it where given (a is bound in their place where not): its
// bindings 0-5 (a, b, y as storage, then their texel views), its ChannelSpan, and whether its
// VEC4 path applies.
struct ChannelSpan {
  int32_t batch, channels, spatial;
  int32_t a_off, b_off, y_off, a4_off, b4_off, y4_off;
  float param;
};
struct ChannelOperands {
  std::vector<Arg> args;
  std::vector<BindingKind> kinds;
  ChannelSpan span;
  bool vec4 = false;
};
ChannelOperands channel_operands(const Tensor& a, const Tensor* b, const Tensor* y, float param);

// out[c] = scale * sum over n, s of x[n][c][s] + beta * out[c].
void channel_sum(Recorder& rec, const Tensor& x, const Tensor& out, float beta = 0.0f, float scale = 1.0f);
// mean[c] and biased var[c] over n, s of x[n][c][s], in one pass over x.
void channel_moments(Recorder& rec, const Tensor& x, const Tensor& mean, const Tensor& var);
// s0[c] = scale * sum g, s1[c] = scale * sum g (x - mean[c]) (batch-norm backward), where g = dy,
// or with `act` g = dy act'(y) for y the saved output of that activation (its backward fused).
void channel_dot(Recorder& rec, const Tensor& x, const Tensor& dy, const Tensor& mean, const Tensor& s0, const Tensor& s1,
                 float scale, Act act = Act::Identity, const Tensor& y = Tensor(), float act_param = 0.0f);
// dst[i] = sum over r < rows of src[r * n + i] + beta * dst[i], n = dst.numel().
void sum_rows(Recorder& rec, const Tensor& src, const Tensor& dst, int64_t rows, float beta = 0.0f);

}  // namespace nvs::kernels
