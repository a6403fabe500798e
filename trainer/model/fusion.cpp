#include "fusion.hpp"

#include "engine/error.hpp"
#include "kernels/activation.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/reduce.hpp"
#include "kernels/softmax.hpp"
#include "trainer/model/batchnorm.hpp"
#include "trainer/model/conv.hpp"

namespace nvs::model {

using kernels::Act;

void build_score_net(Sequential& net, const std::vector<int64_t>& channels) {
  if (channels.empty() || channels.back() != 1) throw Error("fusion: the score layers must end in one channel");
  for (size_t i = 0; i < channels.size(); ++i) {
    Sequential& l = net.add_named<Sequential>("layer" + std::to_string(i + 1));
    l.add<Conv>(kernels::ConvSpec::conv3d(3, 1, 1), channels[i]);
    l.add<BatchNorm>(Act::LeakyRelu, 0.2f);
  }
}

PairFusion::PairFusion(Context& ctx, int64_t batch, int64_t views, const Shape& volume)
    : B_(batch), V_(views), S_(shape_numel(volume)) {
  if (B_ < 1 || V_ < 1 || volume.empty() || volume[0] != 1) throw Error("fusion: a positive batch and views of 1 x D x H x W expected");
  views_shape_ = {B_ * V_};
  views_shape_.insert(views_shape_.end(), volume.begin(), volume.end());
  const Shape pairs = {2, B_ * V_, S_};
  for (Tensor* t : {&s_pairs_, &c_pairs_, &w_, &g_w_, &g_c_, &g_s_}) *t = Tensor::empty(ctx, pairs);
  for (Tensor* t : {&mixed_, &fused_, &g_mixed_, &tmp_, &g_scores_, &g_coarse_}) *t = Tensor::empty(ctx, views_shape_);
}

void PairFusion::pair_up(Recorder& rec, const Tensor& src, const Tensor& dst) const {
  const Tensor flat = src.reshape({B_ * V_, S_});
  for (int64_t b = 0; b < B_; ++b)
    for (int64_t i = 0; i < V_; ++i) {
      const int64_t base = b * V_ + base_[size_t(b)];
      kernels::copy(rec, flat.slice(base, base + 1), dst.slice(0, 1).reshape({B_ * V_, S_}).slice(b * V_ + i, b * V_ + i + 1));
    }
  kernels::copy(rec, flat, dst.slice(1, 2).reshape({B_ * V_, S_}));
}

void PairFusion::unpair(Recorder& rec, const Tensor& g_pairs, const Tensor& g) const {
  const Tensor flat = g.reshape({B_ * V_, S_});
  kernels::copy(rec, g_pairs.slice(1, 2).reshape({B_ * V_, S_}), flat);
  const Tensor as_base = g_pairs.slice(0, 1).reshape({B_ * V_, S_});
  for (int64_t b = 0; b < B_; ++b) {
    const int64_t base = b * V_ + base_[size_t(b)];
    kernels::sum_rows(rec, as_base.slice(b * V_, (b + 1) * V_), flat.slice(base, base + 1), V_, /*beta=*/1.0f);
  }
}

const Tensor& PairFusion::forward(Recorder& rec, const Tensor& scores, const Tensor& coarse, const std::vector<int>& base) {
  if (scores.shape() != views_shape_ || coarse.shape() != views_shape_)
    throw Error("fusion forward: scores " + shape_string(scores.shape()) + " and coarse volumes " + shape_string(coarse.shape()) + ", expected " +
                shape_string(views_shape_));
  if (base.size() != size_t(B_)) throw Error("fusion forward: " + std::to_string(base.size()) + " base views for a batch of " + std::to_string(B_));
  for (int v : base)
    if (v < 0 || v >= V_) throw Error("fusion forward: base view " + std::to_string(v) + " of " + std::to_string(V_));
  base_ = base;
  pair_up(rec, scores, s_pairs_);
  pair_up(rec, coarse, c_pairs_);
  kernels::softmax_forward(rec, s_pairs_, w_, 0);
  const Tensor m = mixed_.reshape({B_ * V_, S_}), t = tmp_.reshape({B_ * V_, S_});
  kernels::mul(rec, w_.slice(0, 1).reshape({B_ * V_, S_}), c_pairs_.slice(0, 1).reshape({B_ * V_, S_}), m);
  kernels::mul(rec, w_.slice(1, 2).reshape({B_ * V_, S_}), c_pairs_.slice(1, 2).reshape({B_ * V_, S_}), t);
  kernels::add(rec, m, t, m);
  kernels::activation_forward(rec, Act::Clamp01, mixed_, fused_, 0.0f);
  return fused_;
}

void PairFusion::backward(Recorder& rec, const Tensor& g_fused) {
  if (g_fused.shape() != views_shape_) throw Error("fusion backward: gradient " + shape_string(g_fused.shape()) + ", expected " + shape_string(views_shape_));
  if (base_.empty()) throw Error("fusion backward: no forward recorded");
  kernels::activation_backward(rec, Act::Clamp01, mixed_, g_fused, g_mixed_, 0.0f);
  const Tensor gm = g_mixed_.reshape({B_ * V_, S_});
  for (int64_t k = 0; k < 2; ++k) {
    // mixed = sum_k w_k c_k: dw_k = g c_k, dc_k = g w_k
    kernels::mul(rec, gm, c_pairs_.slice(k, k + 1).reshape({B_ * V_, S_}), g_w_.slice(k, k + 1).reshape({B_ * V_, S_}));
    kernels::mul(rec, gm, w_.slice(k, k + 1).reshape({B_ * V_, S_}), g_c_.slice(k, k + 1).reshape({B_ * V_, S_}));
  }
  kernels::softmax_backward(rec, w_, g_w_, g_s_, 0);
  unpair(rec, g_s_, g_scores_);
  unpair(rec, g_c_, g_coarse_);
}

}  // namespace nvs::model
