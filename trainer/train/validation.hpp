#pragma once
// Validation during training: the model in eval mode over a split's objects, one fixed base
// view per object, every (base, candidate) pair reconstructed in one forward pass, scored on
// the host against the object's voxels at the evaluation protocol's thresholds (DESIGN.md
// section 7). What it measures is what the model issue asks of a trained NVS-Net: the pair it
// picks against the other ways of weighting the same reconstructions.
#include <array>
#include <atomic>
#include <nlohmann/json.hpp>
#include <span>

#include "trainer/data/device_batches.hpp"
#include "trainer/model/nvs_model.hpp"

namespace nvs::train {

inline constexpr std::array<float, 4> kThresholds{0.2f, 0.3f, 0.4f, 0.5f};
inline constexpr size_t kReportedThreshold = 1;  // val_iou is at 0.3

// |(pred >= th) and (target > 0.5)| / |(pred >= th) or (target > 0.5)|; 1 when both are empty.
double voxel_iou(std::span<const float> pred, std::span<const float> target, float threshold);

// The base view validation gives an object (and, in pix2vox mode, the second view of its
// pair): fixed by the object's name, so every epoch and every run scores the same pairs.
int validation_base(const data::ObjectEntry& object, int views);
int validation_partner(const data::ObjectEntry& object, int views);

// Mean IoUs over the objects, per threshold of kThresholds.
struct Validation {
  int64_t objects = 0;
  // 3d-nvs: the pair argmax p picks (the test protocol); sum_i p_i v_i (what the loss trains);
  // the uniform mean of the v_i (the same reconstructor without NVS-Net); the mean IoU of the
  // pairs (a uniformly random candidate). pix2vox: `selected` is the fixed pair's.
  std::array<double, 4> selected{}, weighted{}, uniform{}, random{};
  double entropy = 0;   // mean entropy of p, nats (log 11 = 2.40 is uniform)
  double base_top = 0;  // how often argmax p is the base view itself
  nlohmann::ordered_json to_json(model::Mode mode) const;  // the metrics.jsonl fields, val_*
};

// Copies, per sample b, views first[b] and second[b] of `all` (B x V x 3 x H x W) into pair
// (B x 2 x 3 x H x W): the pix2vox mode's two-view input.
void gather_pairs(Recorder& rec, const Tensor& all, const std::vector<int>& first, const std::vector<int>& second, const Tensor& pair);

// Runs the model (put in eval mode, and back in training mode after) over every batch of
// `batches` (an unshuffled, unaugmented loader of the validation objects); `pair_images` is
// the pix2vox mode's input tensor. Returns early, with what it has, when *stop becomes true.
Validation validate(Context& ctx, model::NvsModel& model, data::DeviceBatches& batches, const Tensor& pair_images,
                    const std::atomic<bool>& stop);

}  // namespace nvs::train
