#pragma once
// The device side of `nvs eval`: a trained model in eval mode over a split's objects, for each
// object a fixed sample of base views (or all of them), one forward pass per (batch, base)
// reconstructing every pair (base, i) and giving NVS-Net's p; scored on the host at the
// protocol's thresholds. With a Pix2Vox-style model beside it, that model's reconstruction of
// the pair (base, fixed_partner) too. And the sequences of sequential selection.
#include <atomic>
#include <functional>
#include <vector>

#include "engine/context.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/eval/sequential.hpp"
#include "trainer/eval/summary.hpp"
#include "trainer/model/nvs_model.hpp"

namespace nvs::eval {

// The base views evaluated for an object: all `views` when n is 0 or at least views, else n of
// them fixed by the object's name (the same in every run, for every model). An object with
// some views unavailable (Pix3D) has each available view as a base.
std::vector<int> base_sample(const data::ObjectEntry& object, int views, int n);

// What a figure of sample rows needs: one (object, base)'s record and every pair's volume.
struct Sample {
  const data::ObjectEntry* object = nullptr;
  BaseRecord record;
  int voxel_dim = 0;
  std::vector<std::vector<float>> volumes;  // V x D^3, pair (base, i), x y z order
};

struct RecordOptions {
  int bases = 0;     // per object, see base_sample
  int threads = 2;   // image decoding
  int samples = 0;   // keep this many Samples, the first base of objects of distinct categories first
  std::function<void(size_t done, size_t total)> progress;  // after each batch, objects done
};

struct Records {
  std::vector<ObjectRecord> objects;
  std::vector<Sample> samples;
};

// `nvs` in 3d-nvs mode; `pix2vox` (may be null) in pix2vox mode, of the same batch, views and
// image size. Both are left in eval mode. `objects` carry the model's views (their first V).
Records record(Context& ctx, model::NvsModel& nvs, model::NvsModel* pix2vox, const std::vector<const data::ObjectEntry*>& objects,
               int image_size, int voxel_dim, const RecordOptions& o, const std::atomic<bool>& stop);

struct SequenceOptions {
  int bases = 0;      // per object, see base_sample
  int views = 2;      // N: the base and N - 1 views taken one at a time
  int draws = 3;      // random's sequences per base
  size_t threshold = 1;  // the index in kThresholds that IoU (and the oracle's choice) is at
  int threads = 2;
  std::function<void(size_t done, size_t total)> progress;
};

// Sequential selection (sequential.hpp) by `nvs` (in 3d-nvs mode, built for N - 1 seen views),
// left in eval mode: per object the mean over its base views of each selector's IoU at 1 .. N
// views. Each step of each sequence is one forward pass for the whole batch.
std::vector<SequenceRecord> record_sequences(Context& ctx, model::NvsModel& nvs, const std::vector<const data::ObjectEntry*>& objects,
                                             int image_size, int voxel_dim, const SequenceOptions& o, const std::atomic<bool>& stop);

}  // namespace nvs::eval
