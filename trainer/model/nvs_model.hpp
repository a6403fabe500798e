#pragma once
// The 3D-NVS model and its training step (DESIGN.md section 5). Every view of every object in
// the batch is folded into one batch of B V images, so each module runs once per step:
//   features = Encoder(all views)                      (B V) x C x 8 x 8
//   p        = softmax(NvsHead(features of each base)) B x V
//   raw      = Decoder(features), coarse its last channel
//   scores   = the fusion's score net(raw), once per view
//   fused    = pairs (base b, candidate i) weighted by the softmax of their two scores
//   v        = Refiner(fused)                          one volume per pair
//   loss     = mean BCE(sum_i p_i v_i, t)              (kernels::WeightedBce)
// and the backward of all of it, the trunk's gradient from both its uses (the reconstruction
// of every view, and NVS-Net on the base view) added up. state_dict prefixes: encoder.,
// nvs_net., decoder., merger., refiner.
//
// Sequential selection (the paper's future work) generalises the base to the set of views a
// sample has seen so far: NVS-Net reads the mean of their trunk features (for one view, the
// paper's input), each candidate i is fused with all of them (ViewSetFusion), and the same
// weighted loss trains it: p should favour the view that, added to those seen, reconstructs
// best. A model is built for at most max_seen seen views (1: the paper's pairs).
//
// The pix2vox mode is the same reconstructor without NVS-Net, trained on view pairs with equal
// weights: each sample is two views (the caller draws them), base 0, p fixed at all of the
// weight on the pair (0, 1), so the loss is the mean BCE of that pair's reconstruction (the pair
// (0, 0) still runs, and joins the batch statistics of the refiner's batch norms).
#include <memory>
#include <vector>

#include "engine/recorder.hpp"
#include "kernels/loss.hpp"
#include "trainer/model/config.hpp"
#include "trainer/model/decoder.hpp"
#include "trainer/model/encoder.hpp"
#include "trainer/model/fusion.hpp"
#include "trainer/model/nvs_head.hpp"
#include "trainer/model/refiner.hpp"

namespace nvs::model {

class NvsModel {
 public:
  NvsModel(Context& ctx, const ModelConfig& config, int batch, int max_seen = 1);

  int batch() const { return B_; }
  int views() const { return V_; }
  int max_seen() const { return max_seen_; }
  // Records the forward pass alone, in the mode set_training() chose: p from NVS-Net on each
  // sample's base view (fixed in pix2vox mode) and the reconstruction of every (base, candidate)
  // pair. In eval mode pair (b, i) depends on views b and i only: it is the two-view
  // reconstruction of the evaluation protocol. images B x V x 3 x H x W (V = 2 in pix2vox
  // mode), base[b] in [0, V) (0 in pix2vox mode).
  void record_forward(Recorder& rec, const Tensor& images, const std::vector<int>& base) { record_forward(rec, images, seen_bases(base)); }
  // The same with each sample's seen views (the base first; pix2vox mode: {0} only): p from
  // NVS-Net on the mean of their trunk features, set (b, i) fusing them with view i.
  void record_forward(Recorder& rec, const Tensor& images, const SeenViews& seen);
  // Records one training step's forward and backward (gradients zeroed first; the optimizer is
  // the caller's), with voxels B x D^3 (0 or 1) as the targets.
  void record_step(Recorder& rec, const Tensor& images, const Tensor& voxels, const SeenViews& seen);
  void record_step(Recorder& rec, const Tensor& images, const Tensor& voxels, const std::vector<int>& base) {
    record_step(rec, images, voxels, seen_bases(base));
  }
  const Tensor& loss() const { return loss_; }            // 1 value, after the step ran
  const Tensor& probabilities() const { return p_; }      // B x V (fixed in pix2vox mode)
  const Tensor& reconstructions() const;                  // (B V) x 1 x D^3, pair (set) b V + i

  const std::vector<Parameter*>& parameters() const { return params_; }
  const std::vector<Parameter*>& buffers() const { return buffers_; }
  const std::vector<Counter*>& counters() const { return counters_; }
  void set_training(bool on);
  // Builds each module of the model for config c at `batch` samples alone, in turn, with the
  // input shape the model gives it, and visits its layers (Layer::visit): the trunk, NVS-Net,
  // the decoder, the fusion's score net, the refiner. What the model is made of, without ever
  // holding all of it (the paper's does not fit in lavapipe's heap beside a benchmark). The
  // fusion's weighting and the loss are kernels, not layers.
  static void visit_modules(Context& ctx, const ModelConfig& c, int batch, const std::function<void(Layer&)>& f);

 private:
  Mode mode_;
  int B_, V_, max_seen_, dim_;
  int64_t S_;
  Encoder encoder_;
  std::unique_ptr<NvsHead> head_;  // NVS-Net; none in pix2vox mode
  Decoder decoder_;
  Sequential scores_;
  ViewSetFusion fusion_;
  Refiner refiner_;
  kernels::WeightedBce loss_fn_;
  Tensor base_features_, p_, loss_, dv_, dp_, dlogits_;
  std::vector<Parameter*> params_, buffers_;
  std::vector<Counter*> counters_;
};

}  // namespace nvs::model
