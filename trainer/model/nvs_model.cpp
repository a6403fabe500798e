#include "nvs_model.hpp"

#include "engine/error.hpp"
#include "kernels/activation.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/softmax.hpp"
#include "trainer/model/init.hpp"

namespace nvs::model {

namespace {

Shape volume_of(int64_t n, int dim) { return {n, 1, dim, dim, dim}; }

int checked_batch(const ModelConfig& c, int batch) {
  if (batch < 1 || c.views < 2) throw Error("NvsModel: a batch of at least 1 and at least 2 views expected");
  if (c.voxel_dim != 32 || c.decoder.channels.size() != 4)
    throw Error("NvsModel: the decoder's four up-samplings and the refiner make 32^3 volumes, not " + std::to_string(c.voxel_dim) + "^3");
  return batch;
}

}  // namespace

NvsModel::NvsModel(Context& ctx, const ModelConfig& c, int batch, int max_seen)
    : mode_(c.mode),
      B_(checked_batch(c, batch)),
      V_(c.mode == Mode::Nvs ? c.views : 2),
      max_seen_(max_seen),
      dim_(c.voxel_dim),
      S_(int64_t(c.voxel_dim) * c.voxel_dim * c.voxel_dim),
      encoder_(ctx, {int64_t(B_) * V_, 3, c.image_size, c.image_size}, c.trunk),
      decoder_(ctx, encoder_.output_shape(), c.decoder.channels),
      scores_(ctx, decoder_.output_shape()),
      fusion_(ctx, B_, V_, max_seen, {1, c.voxel_dim, c.voxel_dim, c.voxel_dim}),
      refiner_(ctx, volume_of(int64_t(B_) * V_, c.voxel_dim), c.refiner.channels, c.refiner.fc_hidden),
      loss_fn_(ctx, B_, V_, S_) {
  if (max_seen_ < 1 || max_seen_ >= V_ || (c.mode == Mode::Pix2Vox && max_seen_ != 1))
    throw Error("NvsModel: from 1 to " + std::to_string(V_ - 1) + " seen views (1 in pix2vox mode), not " + std::to_string(max_seen_));
  build_score_net(scores_, c.fusion.channels);
  if (mode_ == Mode::Nvs)
    head_ = std::make_unique<NvsHead>(ctx, Shape{B_, encoder_.output_shape()[1], 8, 8}, c.nvs_head.channels, c.nvs_head.fc_hidden, V_);
  base_features_ = Tensor::empty(ctx, {B_, encoder_.output_shape()[1], 8, 8});
  p_ = Tensor::empty(ctx, {B_, V_});
  if (mode_ == Mode::Pix2Vox) {  // all the weight on the pair (view 0, view 1); pair (0, 0) is not trained
    std::vector<float> one_hot(size_t(B_) * 2, 0.0f);
    for (int b = 0; b < B_; ++b) one_hot[size_t(b) * 2 + 1] = 1.0f;
    p_.upload(one_hot);
  }
  dlogits_ = Tensor::empty(ctx, {B_, V_});
  dp_ = Tensor::empty(ctx, {B_, V_});
  dv_ = Tensor::empty(ctx, {B_, V_, S_});
  loss_ = Tensor::empty(ctx, {1});
  encoder_.collect("encoder.", params_, buffers_);
  if (head_) head_->collect(kNvsNetPrefix, params_, buffers_);
  decoder_.collect("decoder.", params_, buffers_);
  scores_.collect("merger.", params_, buffers_);
  refiner_.collect("refiner.", params_, buffers_);
  encoder_.collect_counters("encoder.", counters_);
  if (head_) head_->collect_counters(kNvsNetPrefix, counters_);
  decoder_.collect_counters("decoder.", counters_);
  scores_.collect_counters("merger.", counters_);
  refiner_.collect_counters("refiner.", counters_);
}

const Tensor& NvsModel::reconstructions() const { return refiner_.output(); }

void NvsModel::visit_modules(Context& ctx, const ModelConfig& c, int batch, const std::function<void(Layer&)>& f) {
  const int64_t n = int64_t(checked_batch(c, batch)) * (c.mode == Mode::Nvs ? c.views : 2);  // views or pairs
  Shape features, raw;
  {
    Encoder encoder(ctx, {n, 3, c.image_size, c.image_size}, c.trunk);
    encoder.visit(f);
    features = encoder.output_shape();
  }
  if (c.mode == Mode::Nvs) NvsHead(ctx, Shape{batch, features[1], 8, 8}, c.nvs_head.channels, c.nvs_head.fc_hidden, c.views).visit(f);
  {
    Decoder decoder(ctx, features, c.decoder.channels);
    decoder.visit(f);
    raw = decoder.output_shape();
  }
  {
    Sequential scores(ctx, raw);
    build_score_net(scores, c.fusion.channels);
    scores.visit(f);
  }
  Refiner(ctx, volume_of(n, c.voxel_dim), c.refiner.channels, c.refiner.fc_hidden).visit(f);
}

void NvsModel::set_training(bool on) {
  encoder_.set_training(on);
  if (head_) head_->set_training(on);
  decoder_.set_training(on);
  scores_.set_training(on);
  refiner_.set_training(on);
}

void NvsModel::record_forward(Recorder& rec, const Tensor& images, const SeenViews& seen) {
  const Shape& in = encoder_.input_shape();
  if (images.shape() != Shape{B_, V_, 3, in[2], in[3]})
    throw Error("model: images " + shape_string(images.shape()) + ", expected " + shape_string({B_, V_, 3, in[2], in[3]}));
  if (seen.size() != size_t(B_)) throw Error("model: seen views for " + std::to_string(seen.size()) + " samples, a batch of " + std::to_string(B_));
  for (const std::vector<int>& s : seen) {
    if (s.empty() || s.size() != seen.front().size() || int(s.size()) > max_seen_)
      throw Error("model: every sample must have seen the same number of views, from 1 to " + std::to_string(max_seen_));
    for (int v : s)
      if (v < 0 || v >= V_) throw Error("model: seen view " + std::to_string(v) + " is not one of the " + std::to_string(V_) + " views");
    if (mode_ == Mode::Pix2Vox && s.front() != 0) throw Error("model (pix2vox): each pair's first view is its base (0), not " + std::to_string(s.front()));
  }
  const Tensor& features = encoder_.forward(rec, images.reshape(in));
  if (head_) {
    // NVS-Net's input: the mean of the seen views' trunk features.
    const float share = 1.0f / float(seen.front().size());
    for (int b = 0; b < B_; ++b)
      for (size_t k = 0; k < seen[size_t(b)].size(); ++k) {
        const int64_t row = int64_t(b) * V_ + seen[size_t(b)][k];
        const Tensor src = features.slice(row, row + 1), dst = base_features_.slice(b, b + 1);
        if (k == 0) kernels::scale(rec, share, src, dst);  // the first view's share; then the others' added
        else kernels::axpy(rec, share, src, dst);
      }
    kernels::softmax_forward(rec, head_->forward(rec, base_features_), p_, 1);
  }
  const Tensor& raw = decoder_.forward(rec, features);
  refiner_.forward(rec, fusion_.forward(rec, scores_.forward(rec, raw), decoder_.coarse(), seen));
}

void NvsModel::record_step(Recorder& rec, const Tensor& images, const Tensor& voxels, const SeenViews& seen) {
  const int64_t N = int64_t(B_) * V_;
  if (voxels.shape() != Shape{B_, S_}) throw Error("training step: voxels " + shape_string(voxels.shape()) + ", expected " + shape_string({B_, S_}));
  zero_grads(rec, params_);
  record_forward(rec, images, seen);
  loss_fn_.forward_backward(rec, reconstructions().reshape({B_, V_, S_}), p_, voxels, loss_, dv_, head_ ? dp_ : Tensor());

  // Backward.
  fusion_.backward(rec, refiner_.backward(rec, dv_.reshape(volume_of(N, dim_))));
  const Tensor& g_raw = scores_.backward(rec, fusion_.grad_scores());
  // The coarse volume is raw's last channel and the fusion's input: both gradients add up.
  const int64_t C = g_raw.size(1);
  const Tensor g_rows = g_raw.reshape({N * C, S_});
  const Tensor g_coarse = fusion_.grad_coarse().reshape({N, S_});
  for (int64_t n = 0; n < N; ++n) kernels::axpy(rec, 1.0f, g_coarse.slice(n, n + 1), g_rows.slice(n * C + C - 1, n * C + C));
  const Tensor& g_features = decoder_.backward(rec, g_raw);
  if (head_) {
    kernels::softmax_backward(rec, p_, dp_, dlogits_, 1);
    const Tensor& g_input = head_->backward(rec, dlogits_);
    const float share = 1.0f / float(seen.front().size());
    for (int b = 0; b < B_; ++b)
      for (int v : seen[size_t(b)]) {
        const int64_t row = int64_t(b) * V_ + v;
        kernels::axpy(rec, share, g_input.slice(b, b + 1), g_features.slice(row, row + 1));
      }
  }
  encoder_.backward(rec, g_features);
}

}  // namespace nvs::model
