#pragma once
// Context-aware fusion (Pix2Vox's merger, models/merger.py) as 3D-NVS uses it: a score map per
// view from its raw features (Conv3d k3 p1 + BatchNorm3d + LeakyReLU(0.2) per layer, channels
// 9 -> 16 -> 8 -> 4 -> 2 -> 1 in Pix2Vox-A), computed once per view; then for every set (the
// views a sample has seen, plus one candidate view) the softmax of the set's score maps across
// its members weighs their coarse volumes, and the sum is clamped to [0, 1]. Sets are laid out
// like the views: set b * V + i is sample b's seen views with its view i. The paper's pairs are
// sets of one seen view, the base; a candidate that was seen already counts twice (the base
// with itself: weights 1/2, 1/2, the coarse volume unchanged).
#include <vector>

#include "trainer/model/sequential.hpp"

namespace nvs::model {

// layer1 .. layerK of the merger on raw features `input` (N x C x D x H x W); channels: each
// layer's output, the last 1. state_dict keys layerK.0.weight, layerK.0.bias, layerK.1.*.
void build_score_net(Sequential& net, const std::vector<int64_t>& channels);

// Per sample, the views seen so far (distinct, in [0, V), the base first); every sample of a
// batch has seen as many.
using SeenViews = std::vector<std::vector<int>>;
SeenViews seen_bases(const std::vector<int>& base);  // one seen view a sample: the paper's pairs

class ViewSetFusion {
 public:
  // views: V per sample; max_seen: the most views a sample may have seen (1 for pairs); volume:
  // the shape of one view's coarse volume / score map (1 x D x H x W).
  ViewSetFusion(Context& ctx, int64_t batch, int64_t views, int64_t max_seen, const Shape& volume);

  // scores, coarse: (B V) x 1 x D x H x W; seen as above, at most max_seen views each. Returns
  // the fused volumes, one per set.
  const Tensor& forward(Recorder& rec, const Tensor& scores, const Tensor& coarse, const SeenViews& seen);
  // From dL/d(fused), dL/d(scores) and dL/d(coarse) of the last forward.
  void backward(Recorder& rec, const Tensor& g_fused);
  const Tensor& grad_scores() const { return g_scores_; }
  const Tensor& grad_coarse() const { return g_coarse_; }

 private:
  int64_t members() const { return int64_t(seen_.front().size()) + 1; }
  // The first members() of a [max_seen + 1][B V][S] tensor, member k as (B V) x S.
  Tensor used(const Tensor& sets) const { return sets.slice(0, members()); }
  Tensor member(const Tensor& sets, int64_t k) const { return sets.slice(k, k + 1).reshape({B_ * V_, S_}); }
  // dst[k] = every set's k-th seen view's row of src, dst[members - 1] = src (the candidates).
  void gather_sets(Recorder& rec, const Tensor& src, const Tensor& dst) const;
  // g = the gradient of every role of each view: as a candidate (row for row) and as a seen view
  // of its sample (the sum over the sample's sets).
  void scatter_sets(Recorder& rec, const Tensor& g_sets, const Tensor& g) const;

  int64_t B_, V_, max_seen_, S_;
  Shape views_shape_;
  SeenViews seen_;
  Tensor s_sets_, c_sets_, w_, mixed_, fused_;  // [max_seen + 1][B V][S] sets; w their softmax
  Tensor g_mixed_, g_w_, g_c_, g_s_, tmp_, g_scores_, g_coarse_;
};

}  // namespace nvs::model
