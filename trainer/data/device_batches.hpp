#pragma once
// Training batches on the device: a ring of slots (an images and a voxels tensor each) that an
// uploader thread fills from a BatchLoader as soon as the trainer has let go of them. Decoding,
// augmentation (the loader's threads) and the upload (this one) all run ahead of the device;
// the training step only reads tensors that are already there.
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "batches.hpp"
#include "engine/tensor.hpp"

namespace nvs::data {

class DeviceBatches {
 public:
  struct Slot {
    Tensor images;  // [batch][views][3][size][size]; rows [0, size) hold this batch
    Tensor voxels;  // [batch][dim^3]
    Batch batch;    // the host side (objects, sizes; its image and voxel vectors are emptied)
  };

  // `loader` must outlive this. The tensors are sized for full batches of `views` views of
  // `image_size` px and `voxel_dim`^3 voxels; a batch of other sizes is an error naming them.
  DeviceBatches(Context& ctx, BatchLoader& loader, int batch, int views, int image_size, int voxel_dim, int slots = 2);
  ~DeviceBatches();  // stops the uploader
  DeviceBatches(const DeviceBatches&) = delete;
  DeviceBatches& operator=(const DeviceBatches&) = delete;

  // Starts the loader's epoch (from batch `first`) and the uploads ahead of next().
  void start_epoch(uint64_t epoch, size_t first = 0);
  // The next batch on the device, or nullptr at the epoch's end. The slot stays untouched until
  // the following next() or start_epoch(): call it only when the device is done with this one.
  // Rethrows the loader's or the upload's failure.
  const Slot* next();

 private:
  void upload_loop();
  void stop();

  BatchLoader& loader_;
  std::vector<Slot> slots_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<int> ready_;     // slots filled, in batch order
  std::vector<int> free_;      // slots the uploader may fill
  int held_ = -1;              // the slot the trainer has now
  bool started_ = false;  // touched by the trainer's thread only
  bool ended_ = false, stopping_ = false;
  std::exception_ptr error_;
  std::thread uploader_;
};

}  // namespace nvs::data
