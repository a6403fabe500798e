#include "batches.hpp"

#include <algorithm>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>

#include "augment.hpp"
#include "engine/error.hpp"
#include "image.hpp"
#include "seeded_random.hpp"
#include "voxel_files.hpp"

namespace nvs::data {

namespace {

std::string object_name(const ObjectEntry& e) { return e.category + "/" + e.id; }
std::string square(int n) { return std::to_string(n) + "x" + std::to_string(n); }

// Tags that keep the shuffle's and the augmentation's random streams apart.
constexpr uint64_t kShuffleStream = 1, kAugmentStream = 2;

// Positions in the loader's object list, in the order of `epoch` (Fisher-Yates).
std::vector<size_t> epoch_order(size_t n, bool shuffle, uint64_t seed, uint64_t epoch) {
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t(0));
  if (!shuffle) return order;
  SeededRandom rng(mix_seed({seed, kShuffleStream, epoch}));
  for (size_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng.below(i + 1)]);
  return order;
}

// One object's views and voxels, as the batch lays them out.
struct ObjectSample {
  int image_size = 0, voxel_dim = 0;
  std::vector<float> images;  // [views][3][image_size][image_size]
  std::vector<float> voxels;  // [voxel_dim^3]
};

// The random numbers of each view depend on (seed, epoch, the object's position in the
// loader's list, view) only: the same whichever thread makes it.
ObjectSample load_object(const ObjectEntry& e, size_t position, const BatchOptions& o, uint64_t epoch) {
  ObjectSample s;
  int width0 = 0, height0 = 0;
  size_t plane = 0;
  for (size_t v = 0; v < e.images.size(); ++v) {
    Image im = read_image(e.images[v]);
    if (v == 0) {
      width0 = im.width;
      height0 = im.height;
      if (o.image_size == 0 && width0 != height0)
        throw Error(object_name(e) + ": " + e.images[v].string() + " is " + std::to_string(width0) + "x" + std::to_string(height0) +
                    "; set an image size to resize non-square images");
      s.image_size = o.image_size > 0 ? o.image_size : width0;
      plane = 3 * size_t(s.image_size) * size_t(s.image_size);
      s.images.resize(e.images.size() * plane);
    } else if (im.width != width0 || im.height != height0) {
      throw Error(object_name(e) + ": view " + std::to_string(v) + " (" + e.images[v].string() + ") is " + std::to_string(im.width) + "x" +
                  std::to_string(im.height) + ", view 0 is " + std::to_string(width0) + "x" + std::to_string(height0));
    }
    // One draw per object, shared by its views, as Pix2Vox's transforms draw once per sample.
    prepare_image_into(im, o.image_size, o.augment, mix_seed({o.seed, kAugmentStream, epoch, position}), s.images.data() + v * plane);
  }
  VoxelGrid grid = read_voxels(e.voxels);
  s.voxel_dim = grid.dim;
  s.voxels.resize(grid.occupied.size());
  for (size_t i = 0; i < grid.occupied.size(); ++i) s.voxels[i] = grid.occupied[i] ? 1.0f : 0.0f;
  return s;
}

// One batch being made: its objects are claimed one at a time by the workers.
struct Slot {
  std::vector<size_t> members;  // positions in the loader's object list
  std::vector<ObjectSample> samples;
  std::vector<std::exception_ptr> errors;
  size_t claimed = 0, finished = 0;
  bool ready = false;
  Batch batch;
  std::exception_ptr error;  // what next() rethrows instead of the batch
};

}  // namespace

struct BatchLoader::State {
  std::vector<const ObjectEntry*> objects;
  BatchOptions options;
  int views = 0;

  std::mutex mutex;
  std::condition_variable work;  // workers: an object to make, or stop
  std::condition_variable done;  // consumer: a batch is ready; start_epoch: a worker went idle
  bool stopping = false, started = false, accepting = false;
  uint64_t epoch = 0;
  std::vector<size_t> order;
  size_t batches = 0, next_batch = 0, next_slot = 0;  // consumer's next batch; next batch to open
  std::deque<std::unique_ptr<Slot>> window;           // batches next_batch .. next_slot - 1
  int busy = 0;                                       // workers between a claim and its report
  int delivered_image_size = 0, delivered_voxel_dim = 0;  // of the first batch next() returned
  std::vector<std::thread> workers;

  // Under the lock: keep `prefetch` batches in the making, which bounds the memory held.
  void open_slots() {
    size_t n = objects.size(), b = size_t(options.batch);
    while (window.size() < size_t(options.prefetch) && next_slot < batches) {
      auto s = std::make_unique<Slot>();
      size_t begin = next_slot * b, end = std::min(begin + b, n);
      s->members.assign(order.begin() + ptrdiff_t(begin), order.begin() + ptrdiff_t(end));
      s->samples.resize(s->members.size());
      s->errors.resize(s->members.size());
      s->batch.epoch = epoch;
      s->batch.index = next_slot;
      for (size_t m : s->members) s->batch.objects.push_back(objects[m]);
      window.push_back(std::move(s));
      ++next_slot;
    }
  }

  // Under the lock: the earliest batch with an object nobody has claimed.
  Slot* claimable() {
    if (!accepting) return nullptr;
    for (auto& s : window)
      if (s->claimed < s->members.size()) return s.get();
    return nullptr;
  }

  void worker() {
    std::unique_lock lock(mutex);
    for (;;) {
      Slot* slot = nullptr;
      work.wait(lock, [&] { return stopping || (slot = claimable()) != nullptr; });
      if (stopping) return;
      size_t k = slot->claimed++;
      size_t position = slot->members[k];
      uint64_t made_for = epoch;
      ++busy;
      lock.unlock();
      // Only this worker touches samples[k] and errors[k]; start_epoch waits for busy == 0
      // before it frees the slot.
      try {
        slot->samples[k] = load_object(*objects[position], position, options, made_for);
      } catch (const Error&) {
        slot->errors[k] = std::current_exception();
      } catch (const std::exception& e) {
        slot->errors[k] = std::make_exception_ptr(Error(object_name(*objects[position]) + ": " + e.what()));
      } catch (...) {
        slot->errors[k] = std::make_exception_ptr(Error(object_name(*objects[position]) + ": unknown failure while loading"));
      }
      lock.lock();
      bool last = ++slot->finished == slot->members.size();
      if (last) {
        lock.unlock();
        try {
          assemble(*slot);
        } catch (...) {  // out of memory for the batch: next() reports it, the thread lives on
          slot->error = std::current_exception();
          slot->samples.clear();
        }
        lock.lock();
        slot->ready = true;
      }
      --busy;
      done.notify_all();
    }
  }

  // Outside the lock, by the worker that finished the batch's last object.
  void assemble(Slot& s) {
    for (auto& e : s.errors)
      if (e) {  // the first failing object in batch order: the same message whatever the timing
        s.error = e;
        s.samples.clear();
        return;
      }
    const ObjectSample& first = s.samples.front();
    for (size_t k = 1; k < s.samples.size() && !s.error; ++k) {
      const ObjectSample& o = s.samples[k];
      if (o.image_size == first.image_size && o.voxel_dim == first.voxel_dim) continue;
      std::string name = object_name(*objects[s.members[k]]), first_name = object_name(*objects[s.members[0]]);
      s.error = std::make_exception_ptr(Error(
          o.image_size != first.image_size
              ? name + ": images are " + square(o.image_size) + ", those of " + first_name + " in the same batch " + square(first.image_size)
              : name + ": voxel grid is " + std::to_string(o.voxel_dim) + "^3, that of " + first_name + " in the same batch " +
                    std::to_string(first.voxel_dim) + "^3"));
    }
    if (s.error) {
      s.samples.clear();
      return;
    }
    Batch& b = s.batch;
    b.size = int(s.samples.size());
    b.views = views;
    b.image_size = first.image_size;
    b.voxel_dim = first.voxel_dim;
    b.images.resize(s.samples.size() * first.images.size());
    b.voxels.resize(s.samples.size() * first.voxels.size());
    for (size_t k = 0; k < s.samples.size(); ++k) {
      std::copy(s.samples[k].images.begin(), s.samples[k].images.end(), b.images.begin() + ptrdiff_t(k * first.images.size()));
      std::copy(s.samples[k].voxels.begin(), s.samples[k].voxels.end(), b.voxels.begin() + ptrdiff_t(k * first.voxels.size()));
    }
    s.samples.clear();
  }

  void stop_workers() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    work.notify_all();
    for (auto& t : workers) t.join();
    workers.clear();
  }
};

BatchLoader::BatchLoader(std::vector<const ObjectEntry*> objects, BatchOptions options) : state_(std::make_unique<State>()) {
  const BatchOptions& o = options;
  if (objects.empty()) throw Error("batch loader: no objects");
  if (o.batch < 1) throw Error("batch loader: batch size " + std::to_string(o.batch) + " (at least 1)");
  if (o.threads < 1) throw Error("batch loader: " + std::to_string(o.threads) + " threads (at least 1)");
  if (o.prefetch < 1) throw Error("batch loader: prefetch " + std::to_string(o.prefetch) + " (at least 1 batch)");
  if (o.image_size < 0) throw Error("batch loader: image size " + std::to_string(o.image_size) + " (0 keeps the dataset's)");
  if (o.drop_last && objects.size() < size_t(o.batch))
    throw Error("batch loader: " + std::to_string(objects.size()) + " objects are fewer than one batch of " + std::to_string(o.batch) +
                " (drop_last)");
  check_augment_options(o.augment);
  for (const ObjectEntry* e : objects) {
    if (!e) throw Error("batch loader: a null object in the list");
    if (e->images.empty()) throw Error(object_name(*e) + ": no images");
    if (e->images.size() != objects.front()->images.size())
      throw Error(object_name(*e) + ": " + std::to_string(e->images.size()) + " views, " + object_name(*objects.front()) + " has " +
                  std::to_string(objects.front()->images.size()));
  }
  State& s = *state_;
  s.views = int(objects.front()->images.size());
  s.batches = o.drop_last ? objects.size() / size_t(o.batch) : (objects.size() + size_t(o.batch) - 1) / size_t(o.batch);
  s.objects = std::move(objects);
  s.options = std::move(options);
  try {
    for (int i = 0; i < s.options.threads; ++i) s.workers.emplace_back([&s] { s.worker(); });
  } catch (const std::system_error& e) {
    s.stop_workers();
    throw Error(std::string("batch loader: cannot start a worker thread (") + e.what() + ")");
  }
}

BatchLoader::~BatchLoader() { state_->stop_workers(); }

size_t BatchLoader::batches_per_epoch() const { return state_->batches; }

void BatchLoader::start_epoch(uint64_t epoch, size_t first) {
  State& s = *state_;
  std::unique_lock lock(s.mutex);
  s.accepting = false;  // workers finish the object in hand and take no more of the old epoch
  s.done.wait(lock, [&] { return s.busy == 0; });
  s.window.clear();
  s.epoch = epoch;
  s.order = epoch_order(s.objects.size(), s.options.shuffle, s.options.seed, epoch);
  s.next_batch = s.next_slot = std::min(first, s.batches);
  s.started = s.accepting = true;
  s.open_slots();
  s.work.notify_all();
}

std::optional<Batch> BatchLoader::next() {
  State& s = *state_;
  std::unique_lock lock(s.mutex);
  if (!s.started) throw Error("batch loader: next() before start_epoch()");
  if (s.next_batch == s.batches) return std::nullopt;
  s.done.wait(lock, [&] { return s.window.front()->ready; });
  std::unique_ptr<Slot> slot = std::move(s.window.front());
  s.window.pop_front();
  ++s.next_batch;
  s.open_slots();
  s.work.notify_all();
  lock.unlock();

  if (slot->error) std::rethrow_exception(slot->error);
  Batch& b = slot->batch;
  if (s.delivered_image_size == 0) {
    s.delivered_image_size = b.image_size;
    s.delivered_voxel_dim = b.voxel_dim;
  }
  std::string first = object_name(*b.objects.front());
  if (b.image_size != s.delivered_image_size)
    throw Error(first + ": images are " + square(b.image_size) + ", earlier batches' " + square(s.delivered_image_size));
  if (b.voxel_dim != s.delivered_voxel_dim)
    throw Error(first + ": voxel grid is " + std::to_string(b.voxel_dim) + "^3, earlier batches' " + std::to_string(s.delivered_voxel_dim) + "^3");
  return std::move(b);
}

}  // namespace nvs::data
