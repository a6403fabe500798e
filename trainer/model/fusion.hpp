#pragma once
// Context-aware fusion (Pix2Vox's merger, models/merger.py) as 3D-NVS uses it: a score map per
// view from its raw features (Conv3d k3 p1 + BatchNorm3d + LeakyReLU(0.2) per layer, channels
// 9 -> 16 -> 8 -> 4 -> 2 -> 1 in Pix2Vox-A), computed once per view; then for every pair
// (base view, candidate view) of a sample, the softmax of the two score maps weighs the two
// coarse volumes, and the sum is clamped to [0, 1]. Pairs are laid out like the views: pair
// b * V + i fuses sample b's base view with its view i (i may be the base itself: weights
// 1/2, 1/2, the coarse volume unchanged).
#include <vector>

#include "trainer/model/sequential.hpp"

namespace nvs::model {

// layer1 .. layerK of the merger on raw features `input` (N x C x D x H x W); channels: each
// layer's output, the last 1. state_dict keys layerK.0.weight, layerK.0.bias, layerK.1.*.
void build_score_net(Sequential& net, const std::vector<int64_t>& channels);

class PairFusion {
 public:
  // views: V per sample; volume: the shape of one view's coarse volume / score map (1 x D x H x W).
  PairFusion(Context& ctx, int64_t batch, int64_t views, const Shape& volume);

  // scores, coarse: (B V) x 1 x D x H x W; base[b] in [0, V). Returns the fused volumes, one per pair.
  const Tensor& forward(Recorder& rec, const Tensor& scores, const Tensor& coarse, const std::vector<int>& base);
  // From dL/d(fused), dL/d(scores) and dL/d(coarse) of the last forward.
  void backward(Recorder& rec, const Tensor& g_fused);
  const Tensor& grad_scores() const { return g_scores_; }
  const Tensor& grad_coarse() const { return g_coarse_; }

 private:
  // dst[0] = every pair's base rows of src, dst[1] = src itself (the candidates).
  void pair_up(Recorder& rec, const Tensor& src, const Tensor& dst) const;
  // g += the gradient of both roles of each view: as a candidate (row for row) and as its
  // sample's base (the sum over the sample's pairs).
  void unpair(Recorder& rec, const Tensor& g_pairs, const Tensor& g) const;

  int64_t B_, V_, S_;
  Shape views_shape_;
  std::vector<int> base_;
  Tensor s_pairs_, c_pairs_, w_, mixed_, fused_;  // [2][B V][S] pairs; w their softmax
  Tensor g_mixed_, g_w_, g_c_, g_s_, tmp_, g_scores_, g_coarse_;
};

}  // namespace nvs::model
