#pragma once
// Checkpoints: one safetensors file (DESIGN.md section 8) that PyTorch can load as the model's
// state_dict plus its optimizer's state, and from which training resumes exactly.
//
// Tensors: each parameter and buffer under its state_dict key as F32; each counter (BatchNorm's
// num_batches_tracked) as an I64 scalar, as PyTorch keeps it; Adam's moments as
// "optimizer.<parameter key>.exp_avg" and ".exp_avg_sq", the names of torch.optim.Adam's
// per-parameter state (which PyTorch keys by parameter index; here by name, so that a reader
// needs no parameter order). __metadata__: "step" and "epoch" (decimal), "config" (the
// resolved ModelConfig as JSON) and "trainer" (JSON the trainer keeps for itself: its random
// streams, the loader's position).
//
// Written atomically (safetensors::write: a temporary file beside it, fsync, rename), so a
// crash or a full disk leaves the previous checkpoint readable.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include "engine/safetensors.hpp"
#include "kernels/optimizer.hpp"
#include "trainer/model/config.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::model {

// The live state a checkpoint holds: the model's tensors (Layer::collect, collect_counters)
// and the optimizer's slots (Optimizer::slots(); each slot's param is one of `params`).
// Without slots a checkpoint holds the model only, and restoring ignores optimizer tensors.
struct TrainingState {
  std::vector<Parameter*> params, buffers;
  std::vector<Counter*> counters;
  std::span<kernels::ParamSlot> optimizer;
};

struct CheckpointInfo {
  int64_t step = 0, epoch = 0;
  ModelConfig config;
  nlohmann::json trainer = nlohmann::json::object();
};

// A checkpoint read into host memory.
struct Checkpoint {
  std::filesystem::path path;
  CheckpointInfo info;
  safetensors::File file;  // counters exact, in int64_tensors
};

// Downloads every tensor of `state` (no submitted work may be using them) and writes the file.
// With `finite_only` (training) a non-finite value anywhere is an error naming the tensor, and
// nothing is written: the file there stays the last good state.
void save_checkpoint(const std::filesystem::path& path, const TrainingState& state, const CheckpointInfo& info,
                     bool finite_only = false);
// Reads and checks the file and its metadata; errors name the file.
Checkpoint load_checkpoint(const std::filesystem::path& path);
// Uploads the checkpoint into `state`, whose model must be the one it was made with: a
// checkpoint whose config differs from `running` in a model field (any but "training") is
// refused naming the field and the first tensor whose shape differs, as is one with a tensor
// missing, of another shape, or that `state` has no place for.
//
// With `part`, `state` may be a part of the checkpoint's model (inference: the reconstructor
// without NVS-Net, NVS-Net without the reconstructor; or another mode's model): only the
// tensors it has are loaded, every one of them must be there with its shape, and the configs
// are compared without their "mode".
void restore_checkpoint(const Checkpoint& ckpt, const TrainingState& state, const ModelConfig& running, bool part = false);

}  // namespace nvs::model
