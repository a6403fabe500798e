#pragma once
// NVS-Net alone, for inference (`nvs select`): the Encoder's trunk over a batch of N images,
// NvsHead on its features and the softmax over the views, p = N x views. Its tensors collect
// under NvsModel's names ("encoder.", "nvs_net."), so a training checkpoint restores into it
// with restore_checkpoint(part = true); the reconstructor's tensors stay in the file. Always in
// eval mode: batch norm uses the running statistics, so each image's p depends on it alone.
#include <memory>
#include <vector>

#include "trainer/model/checkpoint.hpp"
#include "trainer/model/config.hpp"
#include "trainer/model/encoder.hpp"
#include "trainer/model/nvs_head.hpp"

namespace nvs::model {

class NextViewNet {
 public:
  // config.mode must be Mode::Nvs: a pix2vox model has no NVS-Net.
  NextViewNet(Context& ctx, const ModelConfig& config, int batch);
  // The net the checkpoint's config describes, filled from it. A pix2vox-preset checkpoint is
  // refused naming the file.
  static std::unique_ptr<NextViewNet> from_checkpoint(Context& ctx, const Checkpoint& ckpt, int batch);

  int batch() const { return N_; }
  int views() const { return V_; }
  int image_size() const { return size_; }
  // images N x 3 x H x W, prepared as the validation prepares them (data/augment.hpp, no
  // augmentation); p lands in probabilities() once the recording has run.
  void record_forward(Recorder& rec, const Tensor& images);
  const Tensor& probabilities() const { return p_; }  // N x views, each row sums to 1

  TrainingState state() const { return {params_, buffers_, counters_, {}}; }

 private:
  int N_, V_, size_;
  Encoder encoder_;
  NvsHead head_;
  Tensor p_;
  std::vector<Parameter*> params_, buffers_;
  std::vector<Counter*> counters_;
};

}  // namespace nvs::model
