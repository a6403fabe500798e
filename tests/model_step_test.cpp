// The whole 3D-NVS training step at tiny widths: it runs, its loss and p are what they must
// be, its gradients match finite differences of its own loss, every module receives gradient,
// and Adam on it overfits two objects.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "kernels/optimizer.hpp"
#include "kernels/random.hpp"
#include "support.hpp"
#include "trainer/model/init.hpp"
#include "trainer/model/nvs_model.hpp"

using namespace nvs;
using namespace nvs::model;

namespace {

// The small preset's structure at a few channels per layer, 28 px images, 2 views (the cost on
// lavapipe is in the 32^3 volumes of every pair, which no width makes small).
ModelConfig tiny(int views = 2) {
  ModelConfig c = preset("small");
  c.image_size = 28;
  c.views = views;
  c.trunk.stages = {{{8}, true, kernels::Act::Relu, false}};
  c.trunk.head_channels = 8;
  c.trunk.head_padding = 0;  // 28 -> 26 -> 24, pool 3 -> 8
  c.trunk.head_pool = 3;
  c.trunk.encoder_channels = 4;  // viewed as 32 x 2^3
  c.nvs_head = {8, 16};
  c.decoder.channels = {16, 8, 8, 8};
  c.fusion.channels = {4, 1};
  c.refiner = {{4, 8, 8}, 32};
  return c;
}

// Two samples of `views` views; each has seen the views `seen` gives (default: one base each).
struct Fixture {
  Context& ctx = test::context();
  ModelConfig config;
  SeenViews seen;
  NvsModel model;
  Tensor images;
  Tensor voxels;

  explicit Fixture(int views = 2, SeenViews seen_views = {{1}, {0}})
      : config(tiny(views)),
        seen(std::move(seen_views)),
        model(ctx, config, 2, int(seen.front().size())),
        images(Tensor::empty(ctx, {2, views, 3, 28, 28})) {
    Recorder rec(ctx);
    initialize(rec, model.parameters(), 1);
    initialize(rec, model.buffers(), 1);
    kernels::random_uniform(rec, images, 11, 0, -1.0f, 1.0f);
    rec.run();
    // Two objects: a ball and a slab.
    std::vector<float> t(2 * 32768, 0.0f);
    for (int x = 0; x < 32; ++x)
      for (int y = 0; y < 32; ++y)
        for (int z = 0; z < 32; ++z) {
          const float dx = x - 15.5f, dy = y - 15.5f, dz = z - 15.5f;
          t[size_t((x * 32 + y) * 32 + z)] = dx * dx + dy * dy + dz * dz < 100 ? 1.0f : 0.0f;
          t[32768 + size_t((x * 32 + y) * 32 + z)] = (y > 10 && y < 16) ? 1.0f : 0.0f;
        }
    voxels = Tensor::from(ctx, {2, 32768}, t);
  }
  float step() {
    Recorder rec(ctx);
    model.record_step(rec, images, voxels, seen);
    rec.run();
    return model.loss().download()[0];
  }
};

}  // namespace

TEST_CASE("The training step runs: finite loss, p a distribution, gradient in every module", "[step][conv]") {
  Fixture f;
  const float loss = f.step();
  CHECK(std::isfinite(loss));
  CHECK(loss > 0.1f);
  CHECK(loss < 2.0f);
  auto p = f.model.probabilities().download();
  for (int b = 0; b < 2; ++b) {
    double sum = 0;
    for (int i = 0; i < 2; ++i) sum += p[size_t(b * 2 + i)];
    CHECK(std::fabs(sum - 1.0) < 1e-5);
  }
  for (const char* module : {"encoder.vgg.", "encoder.layer3.", "nvs_net.", "decoder.layer1.", "decoder.layer5.", "merger.", "refiner.layer1.", "refiner.layer8."}) {
    double largest = 0;
    for (Parameter* q : f.model.parameters())
      if (q->name.rfind(module, 0) == 0)
        for (float g : q->grad.download()) largest = std::max(largest, double(std::fabs(g)));
    INFO(module);
    CHECK(largest > 0);
    CHECK(std::isfinite(largest));
  }
  std::printf("training step at tiny widths: loss %.4f, %zu parameter tensors\n", loss, f.model.parameters().size());
}

TEST_CASE("The training step's gradients match central differences of its loss", "[step][conv]") {
  // The paper's pairs (one base view seen), and sequential selection's sets (two views seen of
  // three: NVS-Net on their mean features, each candidate fused with both).
  const bool sets = GENERATE(false, true);
  INFO((sets ? "two views seen" : "one base view seen"));
  Fixture f = sets ? Fixture(3, {{1, 0}, {2, 1}}) : Fixture();
  f.step();
  // One element each of NVS-Net (through p), the refiner, the decoder and the trunk (through both uses).
  for (const char* name : {"nvs_net.layer3.0.weight", "refiner.layer8.0.weight", "encoder.layer3.0.weight"}) {
    Parameter* q = nullptr;
    for (Parameter* c : f.model.parameters())
      if (c->name == name) q = c;
    REQUIRE(q);
    f.step();
    std::vector<float> value = q->value.download(), grad = q->grad.download();
    size_t at = 0;
    for (size_t i = 0; i < grad.size(); ++i)
      if (std::fabs(grad[i]) > std::fabs(grad[at])) at = i;
    const float h = 3e-3f * std::max(1.0f, std::fabs(value[at]));  // small: ReLU and max-pool kinks lie near
    auto loss_at = [&](float x) {
      std::vector<float> v = value;
      v[at] = x;
      q->value.upload(v);
      return double(f.step());
    };
    const double numeric = (loss_at(value[at] + h) - loss_at(value[at] - h)) / (2.0 * double(h));
    q->value.upload(value);
    const double rel = std::fabs(numeric - grad[at]) / std::max(std::fabs(numeric), 1e-6);
    std::printf("  %-26s[%zu]: analytic %.6g, central difference %.6g (relative %.1e)\n", name, at, double(grad[at]), numeric, rel);
    INFO(name);
    CHECK(rel < 0.05);
  }
}

TEST_CASE("Adam on the training step overfits two objects: the loss falls by more than half in 20 steps", "[step][conv]") {
  Fixture f;
  std::vector<std::pair<Tensor, Tensor>> pg;
  for (Parameter* q : f.model.parameters()) pg.emplace_back(q->value, q->grad);
  kernels::OptimizerConfig oc;
  oc.lr = 1e-2f;
  kernels::Optimizer adam(f.ctx, oc, pg);
  float first = 0, last = 0;
  for (int s = 1; s <= 20; ++s) {
    Recorder rec(f.ctx);
    f.model.record_step(rec, f.images, f.voxels, f.seen);
    adam.step(rec, s);
    rec.run();
    last = f.model.loss().download()[0];
    if (s == 1) first = last;
  }
  std::printf("overfit, 20 Adam steps on 2 objects: loss %.4f -> %.4f\n", first, last);
  CHECK(last < 0.5f * first);
}

TEST_CASE("The pix2vox mode trains the reconstructor alone on view pairs: the loss is the pair's BCE", "[step][conv]") {
  Context& ctx = test::context();
  ModelConfig c = tiny();
  c.mode = Mode::Pix2Vox;
  NvsModel model(ctx, c, 2);
  for (Parameter* q : model.parameters()) CHECK(q->name.rfind("nvs_net.", 0) != 0);
  Tensor images = Tensor::empty(ctx, {2, 2, 3, 28, 28});
  std::vector<float> t(2 * 32768);
  for (size_t i = 0; i < t.size(); ++i) t[i] = (i / 977) % 3 == 0 ? 1.0f : 0.0f;
  Tensor voxels = Tensor::from(ctx, {2, 32768}, t);
  Recorder rec(ctx);
  initialize(rec, model.parameters(), 2);
  initialize(rec, model.buffers(), 2);
  kernels::random_uniform(rec, images, 12, 0, -1.0f, 1.0f);
  model.record_step(rec, images, voxels, {0, 0});
  rec.run();
  // mean over both samples and every voxel of BCE(v of pair (b, 1), t), clamped as the kernel does
  const std::vector<float> v = model.reconstructions().download();
  double want = 0;
  for (int b = 0; b < 2; ++b)
    for (size_t i = 0; i < 32768; ++i) {
      const double r = std::clamp(double(v[(size_t(b) * 2 + 1) * 32768 + i]), 1e-7, 1 - 1e-7), y = t[size_t(b) * 32768 + i];
      want -= (y * std::log(r) + (1 - y) * std::log(1 - r)) / (2.0 * 32768);
    }
  const double got = model.loss().download()[0];
  std::printf("pix2vox mode: loss %.6f, host BCE of the (0, 1) pairs %.6f\n", got, want);
  CHECK(std::fabs(got - want) < 1e-4 * want);
  CHECK_THROWS_WITH(model.record_step(rec, images, voxels, {1, 0}), Catch::Contains("first view is its base"));
}
