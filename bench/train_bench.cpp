// The training step of a preset (the small one by default), as `nvs train` will run it: one
// recording of the forward and backward of every module and Adam, submitted and waited for.
// Random images and targets; samples/s and the device memory the step holds at its peak.
#include <cstdio>

#include "bench.hpp"
#include "kernels/optimizer.hpp"
#include "kernels/random.hpp"
#include "trainer/model/config.hpp"
#include "trainer/model/init.hpp"
#include "trainer/model/nvs_model.hpp"

namespace nvs::bench {

void train_benchmarks(Suite& s) {
  if (!s.wanted("train_step", "step")) return;
  using namespace nvs::model;
  Context& ctx = s.context();
  const ModelConfig c = preset("small");
  const int batch = 1;  // per step: 11 views through the trunk and decoder, 11 pairs refined
  const uint64_t before = ctx.allocator().stats().in_use;
  NvsModel model(ctx, c, batch);
  std::vector<std::pair<Tensor, Tensor>> pg;
  for (Parameter* q : model.parameters()) pg.emplace_back(q->value, q->grad);
  kernels::Optimizer adam(ctx, c.training.optimizer.kernel(), pg);
  Tensor images = Tensor::empty(ctx, {batch, c.views, 3, c.image_size, c.image_size});
  Tensor voxels = Tensor::empty(ctx, {batch, int64_t(c.voxel_dim) * c.voxel_dim * c.voxel_dim});
  {
    Recorder rec(ctx);
    initialize(rec, model.parameters(), 0);
    initialize(rec, model.buffers(), 0);
    kernels::random_uniform(rec, images, 1, 0, -1.0f, 1.0f);
    kernels::random_uniform(rec, voxels, 2, 0, 0.0f, 1.0f);
    rec.run();
  }
  int64_t step = 0;
  Recorder rec(ctx);
  const std::vector<int> base(size_t(batch), 3);
  const double ms = median_ms(s.options().runs, [&] {
    model.record_step(rec, images, voxels, base);
    adam.step(rec, ++step);
    rec.run();
  });
  char shape[128];
  std::snprintf(shape, sizeof shape, "small preset, batch %d x %d views, %d px, %d^3", batch, c.views, c.image_size, c.voxel_dim);
  Result r{"train_step", "step", shape, ms, s.options().runs};
  r.extra["samples_per_s"] = double(batch) / ms * 1e3;
  r.extra["gflop_per_sample"] = 3 * estimate_flops(c).forward() * 1e-9;  // forward + two backward products
  // Nothing is allocated inside a step, so what the model, Adam and the batch hold is its peak.
  r.extra["peak_device_mib"] = double(ctx.allocator().stats().in_use - before) / (1 << 20);
  s.add(std::move(r));
}

}  // namespace nvs::bench
