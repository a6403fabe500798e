#pragma once
// Training batches in host memory, made on background threads ahead of the trainer: every
// view of each object decoded from PNG, resized to the model's input size, augmented as in
// Pix2Vox (DESIGN.md section 6; one draw per object, shared by its views, as Pix2Vox's
// transforms draw once per sample) and laid out as the network reads it, with the object's
// voxels. Deterministic: the same seed gives the same batches, whatever the number of threads.
// No horizontal flip: a mirrored view of an object is not any view of that object.
// DeviceBatches (device_batches.hpp) uploads them ahead of the device.
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "dataset.hpp"

namespace nvs::data {

struct AugmentOptions {
  bool enabled = true;       // off: composite onto the fixed background, normalise only
  float jitter = 0.4f;       // brightness, contrast and saturation factors in [1 - j, 1 + j]
  float pca_noise = 0.1f;    // std of AlexNet-style PCA lighting noise (0: off)
  float background_lo = 225.0f / 255.0f, background_hi = 1.0f;  // random background where alpha is 0
  float fixed_background = 1.0f;  // the background grey when augmentation is off (white)
  float mean = 0.5f, std = 0.5f;  // normalisation after augmentation
};

struct BatchOptions {
  int batch = 8;
  int image_size = 0;        // resize every view to this square size; 0: keep the dataset's
  bool shuffle = true;
  bool drop_last = true;     // training: only whole batches
  uint64_t seed = 0;
  int threads = 2;           // decode/augment threads
  int prefetch = 2;          // batches made ahead of the consumer
  AugmentOptions augment;
};

struct Batch {
  uint64_t epoch = 0, index = 0;  // which batch of which epoch
  int size = 0, views = 0, image_size = 0, voxel_dim = 0;
  std::vector<float> images;      // [size][views][3][image_size][image_size], normalised
  std::vector<float> voxels;      // [size][voxel_dim^3], 0 or 1, x y z order (binvox or Pix3D .mat)
  std::vector<const ObjectEntry*> objects;
};

class BatchLoader {
 public:
  // `objects` must outlive the loader (they point into a Dataset). Throws nvs::Error when the
  // list is empty or smaller than one batch with drop_last.
  BatchLoader(std::vector<const ObjectEntry*> objects, BatchOptions options);
  ~BatchLoader();  // stops the workers
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  size_t batches_per_epoch() const;
  // Starts making the batches of `epoch` (its shuffle and augmentation depend on seed and
  // epoch only) from batch `first` on (a resumed run skips what it did without making it);
  // call before next().
  void start_epoch(uint64_t epoch, size_t first = 0);
  // The next batch of the current epoch in order, or nullopt at its end. Rethrows, as
  // nvs::Error naming the file, a failure to read an image or a voxel file.
  std::optional<Batch> next();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace nvs::data
