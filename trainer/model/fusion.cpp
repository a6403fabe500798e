#include "fusion.hpp"

#include <algorithm>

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

SeenViews seen_bases(const std::vector<int>& base) {
  SeenViews seen;
  for (int v : base) seen.push_back({v});
  return seen;
}

ViewSetFusion::ViewSetFusion(Context& ctx, int64_t batch, int64_t views, int64_t max_seen, const Shape& volume)
    : B_(batch), V_(views), max_seen_(max_seen), S_(shape_numel(volume)) {
  if (B_ < 1 || V_ < 1 || max_seen_ < 1 || volume.empty() || volume[0] != 1)
    throw Error("fusion: a positive batch, views and seen views, and views of 1 x D x H x W expected");
  views_shape_ = {B_ * V_};
  views_shape_.insert(views_shape_.end(), volume.begin(), volume.end());
  const Shape sets = {max_seen_ + 1, B_ * V_, S_};
  for (Tensor* t : {&s_sets_, &c_sets_, &w_, &g_w_, &g_c_, &g_s_}) *t = Tensor::empty(ctx, sets);
  for (Tensor* t : {&mixed_, &fused_, &g_mixed_, &tmp_, &g_scores_, &g_coarse_}) *t = Tensor::empty(ctx, views_shape_);
}

void ViewSetFusion::gather_sets(Recorder& rec, const Tensor& src, const Tensor& dst) const {
  const Tensor flat = src.reshape({B_ * V_, S_});
  const int64_t last = members() - 1;
  for (int64_t k = 0; k < last; ++k)
    for (int64_t b = 0; b < B_; ++b) {
      const int64_t row = b * V_ + seen_[size_t(b)][size_t(k)];
      for (int64_t i = 0; i < V_; ++i) kernels::copy(rec, flat.slice(row, row + 1), member(dst, k).slice(b * V_ + i, b * V_ + i + 1));
    }
  kernels::copy(rec, flat, member(dst, last));
}

void ViewSetFusion::scatter_sets(Recorder& rec, const Tensor& g_sets, const Tensor& g) const {
  const Tensor flat = g.reshape({B_ * V_, S_});
  const int64_t last = members() - 1;
  kernels::copy(rec, member(g_sets, last), flat);
  for (int64_t k = 0; k < last; ++k)
    for (int64_t b = 0; b < B_; ++b) {
      const int64_t row = b * V_ + seen_[size_t(b)][size_t(k)];
      kernels::sum_rows(rec, member(g_sets, k).slice(b * V_, (b + 1) * V_), flat.slice(row, row + 1), V_, /*beta=*/1.0f);
    }
}

const Tensor& ViewSetFusion::forward(Recorder& rec, const Tensor& scores, const Tensor& coarse, const SeenViews& seen) {
  if (scores.shape() != views_shape_ || coarse.shape() != views_shape_)
    throw Error("fusion forward: scores " + shape_string(scores.shape()) + " and coarse volumes " + shape_string(coarse.shape()) + ", expected " +
                shape_string(views_shape_));
  if (seen.size() != size_t(B_)) throw Error("fusion forward: seen views for " + std::to_string(seen.size()) + " samples, a batch of " + std::to_string(B_));
  for (const std::vector<int>& s : seen) {
    if (s.empty() || s.size() != seen.front().size() || int64_t(s.size()) > max_seen_)
      throw Error("fusion forward: every sample must have seen the same number of views, 1 to " + std::to_string(max_seen_));
    for (size_t k = 0; k < s.size(); ++k) {
      if (s[k] < 0 || s[k] >= V_) throw Error("fusion forward: seen view " + std::to_string(s[k]) + " of " + std::to_string(V_));
      if (std::find(s.begin(), s.begin() + std::ptrdiff_t(k), s[k]) != s.begin() + std::ptrdiff_t(k))
        throw Error("fusion forward: view " + std::to_string(s[k]) + " seen twice");
    }
  }
  seen_ = seen;
  gather_sets(rec, scores, s_sets_);
  gather_sets(rec, coarse, c_sets_);
  kernels::softmax_forward(rec, used(s_sets_), used(w_), 0);
  // mixed = sum_k w_k c_k
  const Tensor m = mixed_.reshape({B_ * V_, S_}), t = tmp_.reshape({B_ * V_, S_});
  kernels::mul(rec, member(w_, 0), member(c_sets_, 0), m);
  for (int64_t k = 1; k < members(); ++k) {
    kernels::mul(rec, member(w_, k), member(c_sets_, k), t);
    kernels::add(rec, m, t, m);
  }
  kernels::activation_forward(rec, Act::Clamp01, mixed_, fused_, 0.0f);
  return fused_;
}

void ViewSetFusion::backward(Recorder& rec, const Tensor& g_fused) {
  if (g_fused.shape() != views_shape_) throw Error("fusion backward: gradient " + shape_string(g_fused.shape()) + ", expected " + shape_string(views_shape_));
  if (seen_.empty()) throw Error("fusion backward: no forward recorded");
  kernels::activation_backward(rec, Act::Clamp01, mixed_, g_fused, g_mixed_, 0.0f);
  const Tensor gm = g_mixed_.reshape({B_ * V_, S_});
  for (int64_t k = 0; k < members(); ++k) {
    // mixed = sum_k w_k c_k: dw_k = g c_k, dc_k = g w_k
    kernels::mul(rec, gm, member(c_sets_, k), member(g_w_, k));
    kernels::mul(rec, gm, member(w_, k), member(g_c_, k));
  }
  kernels::softmax_backward(rec, used(w_), used(g_w_), used(g_s_), 0);
  scatter_sets(rec, g_s_, g_scores_);
  scatter_sets(rec, g_c_, g_coarse_);
}

}  // namespace nvs::model
