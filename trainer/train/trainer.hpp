#pragma once
// `nvs train`: the 3D-NVS model (or the pix2vox baseline) trained on a dataset, in a run
// directory that always holds a consistent, resumable state:
//   RUN/config.json         the full resolved ModelConfig
//   RUN/metrics.jsonl       a line per logged step ({"step", "epoch", "loss", "samples_per_s"})
//                           and per epoch (also "epoch_loss", "seconds" and the val_* figures
//                           of validation.hpp)
//   RUN/last.safetensors    the latest state: weights, buffers, Adam's moments, step, epoch, the
//                           position in the epoch, the metrics lines it covers and the pretrained
//                           trunk the run started from with how many of its modules stay frozen
//   RUN/best.safetensors    the state of the epoch with the best validation IoU
// Checkpoints are written atomically (model/checkpoint.hpp). Every random draw depends on the
// seed and the step or epoch only (the loader's shuffle and augmentation, the base views), and
// the device's arithmetic is deterministic, so a resumed run repeats an uninterrupted one.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "engine/context.hpp"

namespace nvs::train {

struct TrainOptions {
  std::filesystem::path data, out;
  std::string preset;  // a preset's name or a config file; empty: the device's default
  std::optional<int> epochs, batch;
  std::optional<double> lr;
  std::optional<uint64_t> seed;
  bool resume = false;                         // continue RUN/last.safetensors
  // A new run's trunk from a converted torchvision VGG (scripts/convert_vgg16.py, model/pretrained.hpp),
  // its first training.frozen_trunk_layers modules then frozen; empty: the trunk trains from scratch,
  // nothing frozen. Recorded in the checkpoints' trainer metadata, so that --resume freezes the same.
  std::filesystem::path init_trunk;
  // A new run's reconstructor (every tensor but NVS-Net's, nvs_net.*) from another run's
  // checkpoint of the same model but for its mode, typically a pix2vox run: NVS-Net then learns
  // against a reconstructor that already tells the views apart, instead of both starting from
  // nothing (from scratch the head settles on one view for every image before the
  // reconstructor's pairs differ; README "What training achieves"). Adam starts afresh.
  std::filesystem::path warm_start;
  int checkpoint_every = 50;  // steps between writes of last.safetensors (and at every epoch's end)
  int64_t max_steps = 0;      // stop, saved and resumable, once the run has made this many steps; 0: none
  int threads = 2;            // image decoding and augmentation
};

struct TrainResult {
  int64_t steps = 0, epochs = 0;   // done in all, this session and earlier ones
  double best_val_iou = -1;        // -1: no validation objects
  int64_t best_epoch = -1;
  bool stopped = false;            // by *stop or max_steps before the last epoch: resumable
  double seconds = 0;              // this session
};

// Runs until the config's epochs are done, *stop becomes true (Ctrl-C: the step in flight
// finishes, last.safetensors is written) or max_steps is reached. Errors are nvs::Error with a
// one-line message naming the file or the step; a non-finite loss stops the run without writing
// a checkpoint (the last one stays the last good state), naming the step and the first tensor
// that went non-finite. Progress goes to stderr (a bar on a terminal, a line per epoch
// otherwise).
TrainResult train(Context& ctx, const TrainOptions& options, const std::atomic<bool>& stop);

}  // namespace nvs::train
