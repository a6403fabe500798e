// Batches uploaded ahead of the device hold exactly what the host-side loader makes.
#include <filesystem>

#include "support.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/device_batches.hpp"
#include "trainer/data/renderer.hpp"
#include "trainer/data/store_writer.hpp"
#include "trainer/data/voxels.hpp"

using namespace nvs::data;
namespace fs = std::filesystem;

TEST_CASE("device batches equal the loader's host batches, epoch after epoch", "[batches]") {
  auto& ctx = nvs::test::context();
  nvs::test::ScratchDir scratch("device-batches");
  const fs::path dir = scratch.path / "store";
  RenderOptions ro;
  ro.size = 16;
  Renderer renderer(ctx, ro);
  StoreWriter store(dir, 11, ro, 8);
  std::vector<StoreObject> objects;
  for (int i = 0; i < 3; ++i) {
    VoxelGrid g = VoxelGrid::empty(4);
    g.occupied[g.index(1, 1, 1)] = g.occupied[g.index(2, 1 + i % 2, 1)] = g.occupied[g.index(1, 2, 2)] = 1;
    objects.push_back({"chair", std::string(1, char('a' + i)), Split::Train});
    store.write(objects.back(), voxel_mesh(g), renderer);
  }
  store.write_index(objects, 0);
  Dataset ds = Dataset::open(dir);

  BatchOptions opt;
  opt.batch = 2;
  opt.drop_last = false;
  opt.seed = 3;
  BatchLoader feeding(ds.split(Split::Train), opt), host(ds.split(Split::Train), opt);
  DeviceBatches device(ctx, feeding, 2, 11, 16, 8);
  for (uint64_t epoch = 0; epoch < 2; ++epoch) {
    device.start_epoch(epoch);
    host.start_epoch(epoch);
    int batches = 0;
    while (const DeviceBatches::Slot* s = device.next()) {
      std::optional<Batch> want = host.next();
      REQUIRE(want);
      CHECK(s->batch.size == want->size);
      CHECK(s->batch.objects == want->objects);
      CHECK(s->images.slice(0, want->size).download() == want->images);
      CHECK(s->voxels.slice(0, want->size).download() == want->voxels);
      ++batches;
    }
    CHECK_FALSE(host.next());
    CHECK(batches == 2);  // 2 + 1 objects
  }
}

TEST_CASE("device batches refuse a batch that does not fit their slots, and next() before an epoch", "[batches]") {
  auto& ctx = nvs::test::context();
  BatchOptions opt;
  opt.batch = 1;
  ObjectEntry missing{"chair", "x", Split::Train, "/nonexistent/model.binvox", {"/nonexistent/00.png"}, {ViewInfo{}}, std::nullopt};
  BatchLoader loader({&missing}, opt);
  DeviceBatches device(ctx, loader, 1, 1, 16, 8);
  CHECK_THROWS_WITH(device.next(), Catch::Contains("before start_epoch"));
  device.start_epoch(0);
  CHECK_THROWS_WITH(device.next(), Catch::Contains("/nonexistent/"));  // the loader's failure, naming the file
}
