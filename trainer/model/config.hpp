#pragma once
// The model and its training as one value: the sizes DESIGN.md section 5 leaves open, so that
// one builder makes both the paper's model and a small one that trains on lavapipe. Presets
// are JSON files (presets/*.json) compiled into the binary; a user's file overrides any field.
//
// What the config fixes by leaving it out (Pix2Vox-A and the paper, DESIGN.md section 5):
// - trunk: per stage, per entry of `channels` a Conv2d 3x3 padding 1 (+ BatchNorm2d) + the
//   stage's activation; MaxPool2d(2) after the stage when `pool`. Then Pix2Vox-A's head:
//   layer1 Conv2d 3x3 padding head_padding to head_channels + BN + ELU; layer2 the same +
//   MaxPool2d(head_pool); layer3 Conv2d 1x1 to encoder_channels + BN + ELU. The result,
//   encoder_channels x 8 x 8, is the Encoder's output and NVS-Net's trunk.
// - NVS-Net head: Conv2d 3x3 stride 2 padding 1 to channels x 4 x 4 + BN + ELU, flatten,
//   Linear to fc_hidden + ELU, Linear to `views`, softmax.
// - decoder: the 8 x 8 map viewed as (8 encoder_channels) x 2^3 (always exact: 64 values per
//   channel, 8 per voxel); per entry of `channels` a ConvTranspose3d k4 s2 p1 (no bias) + BN3d
//   + ReLU; then ConvTranspose3d k1 to 1 + sigmoid: the coarse volume. The last entry is the
//   raw feature map's width: raw feature = that map and the coarse volume (8 + 1 = 9, paper).
// - fusion: per entry Conv3d k3 p1 + BN3d + LeakyReLU(0.2), from the raw feature; the last
//   entry is the score map (1).
// - refiner: per entry Conv3d k4 p2 + BN3d + LeakyReLU(0.2) + MaxPool3d(2); Linear from the
//   flattened last map to fc_hidden + ReLU and back + ReLU; the up path mirrors the down path
//   (ConvTranspose3d k4 s2 p1 + BN + ReLU, the last to 1 channel + sigmoid) with skips.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "engine/device_profile.hpp"
#include "kernels/activation.hpp"
#include "kernels/optimizer.hpp"

namespace nvs::model {

// "3d-nvs": NVS-Net weights the reconstructions of every (base, candidate) pair; "pix2vox":
// the same reconstructor on random view pairs with equal weights, no NVS-Net.
enum class Mode { Nvs, Pix2Vox };

struct TrunkStage {
  std::vector<int64_t> channels;  // one 3x3 convolution per entry
  bool batch_norm = true;
  kernels::Act activation = kernels::Act::Relu;  // Relu or Elu
  bool pool = false;  // MaxPool2d(2) after the stage
  bool operator==(const TrunkStage&) const = default;
};

struct TrunkConfig {
  std::vector<TrunkStage> stages;
  int64_t head_channels = 0;
  int head_padding = 0;
  int head_pool = 0;
  int64_t encoder_channels = 0;
  bool operator==(const TrunkConfig&) const = default;
};

struct NvsHeadConfig {
  int64_t channels = 0, fc_hidden = 0;
  bool operator==(const NvsHeadConfig&) const = default;
};

struct LayerWidths {  // the decoder's and the fusion's output channels, layer by layer
  std::vector<int64_t> channels;
  bool operator==(const LayerWidths&) const = default;
};

struct RefinerConfig {
  std::vector<int64_t> channels;  // the down path's output channels (from 1)
  int64_t fc_hidden = 0;
  bool operator==(const RefinerConfig&) const = default;
};

// torch.optim.Adam's settings; doubles so that a config file's 1e-4 reads back as written.
struct AdamConfig {
  double lr = 0, beta1 = 0, beta2 = 0, eps = 0, weight_decay = 0;
  double max_grad_norm = 0;  // clip_grad_norm_ over all parameters; 0: no clipping
  // NVS-Net's own layers (nvs_net.*) learn at lr x this (the shared trunk at lr): its head sees
  // one base view a sample where the reconstructor sees every view and pair. 1 (the paper: one
  // rate for every layer) when a config leaves it out.
  double nvs_net_lr_scale = 1;
  kernels::OptimizerConfig kernel() const;
  bool operator==(const AdamConfig&) const = default;
};

struct TrainingConfig {
  int batch = 0, epochs = 0;
  uint64_t seed = 0;
  int log_every = 0;  // steps between metrics lines
  // With a pretrained trunk: its first N modules, numbered as PyTorch numbers the trunk's
  // nn.Sequential (each Conv2d, BatchNorm2d, activation and MaxPool2d one index), keep their
  // weights. The paper's "first 9 layers" of VGG16-bn: conv1_1 .. conv2_1 and its batch norm.
  int frozen_trunk_layers = 0;
  // Sequential selection: each step, every sample has seen from 1 to seen_views views (the
  // count drawn per step, the views per sample: the base and others at random), NVS-Net reads
  // them and every candidate is fused with them all. 1 (a config leaving it out): the paper's
  // pairs of a base view and a candidate.
  int seen_views = 1;
  AdamConfig optimizer;
  bool operator==(const TrainingConfig&) const = default;
};

struct ModelConfig {
  Mode mode = Mode::Nvs;
  int image_size = 0;  // square RGB input, pixels
  int views = 0;       // views per object: NVS-Net's classes, the candidates of each base view
  int voxel_dim = 0;   // the output's side: 2 * 2^(decoder layers)
  TrunkConfig trunk;
  NvsHeadConfig nvs_head;  // unused in pix2vox mode, but still checked
  LayerWidths decoder, fusion;
  RefinerConfig refiner;
  TrainingConfig training;
  bool operator==(const ModelConfig&) const = default;
};

// An embedded preset ("small", "paper", "pix2vox"), or a JSON file whose fields override the
// preset named by its optional "base" key (default "small"); objects merge key by key, any
// other value (arrays included) replaces the base's. Errors name the file and the key. (The
// pix2vox preset itself is small's, with another mode, by "base".)
ModelConfig preset(std::string_view name_or_file);
std::vector<std::string> preset_names();
// "small" on CPU devices (and virtual or unknown ones), "paper" on GPUs.
std::string default_preset_for(DeviceType type);

// Every field. from_json refuses unknown keys (a top-level "comment" string is allowed and
// ignored), missing ones, wrong types and values the model cannot be built with, in a one-line
// error starting "WHERE: ".
nlohmann::json to_json(const ModelConfig& c);
ModelConfig from_json(const nlohmann::json& j, const std::string& where);

// The trunk's spatial side: the input, after each pooled stage, after each of the head's 3x3
// convolutions and after its pool: {228, 114, 57, 28, 26, 24, 8} for the paper (PyTorch's
// floor mode takes 57 to 28, so 228 px ends where Pix2Vox's 224 does). Valid configs end at 8.
std::vector<int> trunk_sizes(const ModelConfig& c);

// Forward FLOPs per sample (2 per multiply-add, convolutions and linear layers only) by module:
// 3d-nvs runs the trunk, the decoder and the fusion's score maps once per view (NVS-Net reads
// the base view's trunk output from that pass), the refiner once per (base, candidate) pair;
// pix2vox runs two views and one pair. A training step costs about 3x forward: each backward
// is a data and a weight product as costly as the forward's.
struct FlopEstimate {
  double trunk = 0, nvs_head = 0, decoder = 0, fusion = 0, refiner = 0;
  double forward() const { return trunk + nvs_head + decoder + fusion + refiner; }
};
FlopEstimate estimate_flops(const ModelConfig& c);

}  // namespace nvs::model
