#include "next_view_net.hpp"

#include "engine/error.hpp"
#include "kernels/softmax.hpp"

namespace nvs::model {

namespace {

int checked_batch(const ModelConfig& c, int batch) {
  if (c.mode != Mode::Nvs) throw Error("NextViewNet: a pix2vox-mode config has no NVS-Net");
  if (batch < 1) throw Error("NextViewNet: a batch of at least 1 expected, not " + std::to_string(batch));
  return batch;
}

}  // namespace

NextViewNet::NextViewNet(Context& ctx, const ModelConfig& c, int batch)
    : N_(checked_batch(c, batch)),
      V_(c.views),
      size_(c.image_size),
      encoder_(ctx, {N_, 3, c.image_size, c.image_size}, c.trunk),
      head_(ctx, encoder_.output_shape(), c.nvs_head.channels, c.nvs_head.fc_hidden, c.views),
      p_(Tensor::empty(ctx, {N_, c.views})) {
  encoder_.collect("encoder.", params_, buffers_);
  head_.collect(kNvsNetPrefix, params_, buffers_);
  encoder_.collect_counters("encoder.", counters_);
  head_.collect_counters(kNvsNetPrefix, counters_);
  encoder_.set_training(false);
  head_.set_training(false);
}

std::unique_ptr<NextViewNet> NextViewNet::from_checkpoint(Context& ctx, const Checkpoint& ckpt, int batch) {
  if (ckpt.info.config.mode != Mode::Nvs)
    throw Error(ckpt.path.string() + ": a pix2vox-preset checkpoint has no NVS-Net to select views with");
  auto net = std::make_unique<NextViewNet>(ctx, ckpt.info.config, batch);
  restore_checkpoint(ckpt, net->state(), ckpt.info.config, /*part=*/true);
  return net;
}

void NextViewNet::record_forward(Recorder& rec, const Tensor& images) {
  if (images.shape() != encoder_.input_shape())
    throw Error("NVS-Net: images " + shape_string(images.shape()) + ", expected " + shape_string(encoder_.input_shape()));
  kernels::softmax_forward(rec, head_.forward(rec, encoder_.forward(rec, images)), p_, 1);
}

}  // namespace nvs::model
