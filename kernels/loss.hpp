#pragma once
// Losses and evaluation counts on the device.
#include <vector>

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

// The 3D-NVS loss (paper eq. 2): V is B x K x N volumes in (0, 1), p B x K view
// probabilities, t B x N targets; r = sum_k p_k V_k clamped to [eps, 1 - eps];
// loss = mean over B, N of BCE(r, t). Planned per shape.
class WeightedBce {
 public:
  WeightedBce(Context& ctx, int64_t batch, int64_t views, int64_t voxels, float eps = 1e-7f);
  // loss (1 element); dV and dp (same shapes as V and p) when defined.
  void forward_backward(Recorder& rec, const Tensor& V, const Tensor& p, const Tensor& t, const Tensor& loss, const Tensor& dV,
                        const Tensor& dp) const;

 private:
  int64_t B_, K_, N_;
  float eps_;
  Tensor part_;  // the chunks' partial sums
};

// Plain mean BCE(r, t) over all elements, r clamped to [eps, 1 - eps]; dr when defined.
void bce(Recorder& rec, const Tensor& r, const Tensor& t, const Tensor& loss, const Tensor& dr, float eps = 1e-7f);

// counts[b][0][j] = |{pred >= th_j} and {target > 0.5}|, counts[b][1][j] = the union, for
// pred and target of B x N (any trailing shape) and up to 8 thresholds.
void iou_counts(Recorder& rec, const Tensor& pred, const Tensor& target, const std::vector<float>& thresholds, const Tensor& counts);

}  // namespace nvs::kernels
