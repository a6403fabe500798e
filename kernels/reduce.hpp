#pragma once
// Reductions over the batch and space of N x C x S tensors, in a fixed order (the same
// result on every run): per-channel sums (bias gradients, batch-norm statistics) and sums of
// stacked rows (split-K partials).
#include "engine/recorder.hpp"
#include "engine/tensor.hpp"
#include "kernels/activation.hpp"

namespace nvs::kernels {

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
