#include "device_batches.hpp"

#include <algorithm>
#include <string>

#include "engine/error.hpp"

namespace nvs::data {

DeviceBatches::DeviceBatches(Context& ctx, BatchLoader& loader, int batch, int views, int image_size, int voxel_dim, int slots)
    : loader_(loader) {
  if (batch < 1 || views < 1 || image_size < 1 || voxel_dim < 1 || slots < 2)
    throw Error("device batches: batch, views, image size and voxel size must be positive and slots at least 2");
  for (int i = 0; i < slots; ++i) {
    Slot s;
    s.images = Tensor::empty(ctx, {batch, views, 3, image_size, image_size});
    s.voxels = Tensor::empty(ctx, {batch, int64_t(voxel_dim) * voxel_dim * voxel_dim});
    slots_.push_back(std::move(s));
  }
}

DeviceBatches::~DeviceBatches() { stop(); }

void DeviceBatches::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (uploader_.joinable()) uploader_.join();  // it finishes at most the batch it is waiting for
}

void DeviceBatches::start_epoch(uint64_t epoch, size_t first) {
  stop();
  loader_.start_epoch(epoch, first);
  ready_.clear();
  free_.clear();
  for (int i = 0; i < int(slots_.size()); ++i) free_.push_back(i);
  held_ = -1;
  ended_ = stopping_ = false;
  error_ = nullptr;
  started_ = true;
  uploader_ = std::thread([this] { upload_loop(); });
}

void DeviceBatches::upload_loop() {
  for (;;) {
    int slot;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return stopping_ || !free_.empty(); });
      if (stopping_) return;
      slot = free_.front();
      free_.erase(free_.begin());
    }
    try {
      std::optional<Batch> b = loader_.next();
      if (!b) {
        std::lock_guard lock(mutex_);
        ended_ = true;
        changed_.notify_all();
        return;
      }
      Slot& s = slots_[size_t(slot)];
      const Shape& shape = s.images.shape();
      if (b->size > shape[0] || b->views != shape[1] || b->image_size != shape[3] || int64_t(b->voxels.size()) != int64_t(b->size) * s.voxels.size(1))
        throw Error("device batches: a batch of " + std::to_string(b->size) + " objects x " + std::to_string(b->views) + " views of " +
                    std::to_string(b->image_size) + " px and " + std::to_string(b->voxel_dim) + "^3 voxels does not fit slots of " +
                    shape_string(shape) + " and " + shape_string(s.voxels.shape()));
      s.images.slice(0, b->size).upload(b->images);
      s.voxels.slice(0, b->size).upload(b->voxels);
      b->images = {};
      b->voxels = {};
      s.batch = std::move(*b);
      std::lock_guard lock(mutex_);
      ready_.push_back(slot);
    } catch (...) {
      std::lock_guard lock(mutex_);
      error_ = std::current_exception();
      ended_ = true;
      changed_.notify_all();
      return;
    }
    changed_.notify_all();
  }
}

const DeviceBatches::Slot* DeviceBatches::next() {
  if (!started_) throw Error("device batches: next() before start_epoch()");
  std::unique_lock lock(mutex_);
  if (held_ >= 0) free_.push_back(held_);  // the trainer is done with it
  held_ = -1;
  changed_.notify_all();
  changed_.wait(lock, [&] { return !ready_.empty() || ended_; });
  if (!ready_.empty()) {
    held_ = ready_.front();
    ready_.erase(ready_.begin());
    return &slots_[size_t(held_)];
  }
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
  return nullptr;
}

}  // namespace nvs::data
