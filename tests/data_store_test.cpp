// The store writer and reader together: what `nvs data make` writes, Dataset::open reads back,
// and a failed object leaves nothing behind.
#include <filesystem>

#include "support.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/renderer.hpp"
#include "trainer/data/store_writer.hpp"
#include "trainer/data/voxels.hpp"

using namespace nvs::data;
namespace fs = std::filesystem;

TEST_CASE("a store written by StoreWriter reads back through Dataset::open", "[store]") {
  nvs::test::ScratchDir scratch("store-test");
  const fs::path dir = scratch.path / "store";
  // An L-shaped block of cells as the object: a closed mesh with a known voxel grid.
  VoxelGrid shape = VoxelGrid::empty(4);
  shape.occupied[shape.index(1, 1, 1)] = shape.occupied[shape.index(2, 1, 1)] = shape.occupied[shape.index(1, 2, 1)] = 1;
  Mesh mesh = voxel_mesh(shape, {0.3f, 0.6f, 0.9f});

  RenderOptions ro;
  ro.size = 24;
  Renderer renderer(nvs::test::context(), ro);
  StoreWriter store(dir, 11, ro, 16);
  std::vector<StoreObject> objects = {{"chair", "a1", Split::Train}, {"table", "b2", Split::Test}};
  for (const auto& o : objects) {
    CHECK_FALSE(store.complete(o));
    store.write(o, mesh, renderer);
    CHECK(store.complete(o));
  }
  store.write_index(objects, 5);

  Dataset ds = Dataset::open(dir);
  CHECK(ds.layout() == "nvs");
  CHECK(ds.view_count() == 11);
  CHECK(ds.image_size() == 24);
  REQUIRE(ds.objects().size() == 2);
  CHECK(ds.split(Split::Test).size() == 1);
  const ObjectEntry& e = ds.objects()[1];
  CHECK(e.category == "table");
  REQUIRE(e.images.size() == 11);
  for (size_t i = 0; i < 11; ++i) {
    CHECK(fs::is_regular_file(e.images[i]));
    CHECK(e.views[i].view_index == int(i));
    CHECK(e.views[i].azimuth == view_set(11)[i].azimuth);
    CHECK(e.views[i].elevation == view_set(11)[i].elevation);
    CHECK(e.views[i].distance == ro.camera.distance);
  }
  VoxelGrid back = read_binvox(e.voxels);
  CHECK(back.occupied == voxelize(mesh, 16).occupied);
  CHECK(back.count() == 3 * 64);  // each cell of the 4^3 grid is 4^3 cells of the 16^3 one
  CHECK(read_image(e.images[0]).width == 24);

  // A failing object (no triangles) leaves neither its directory nor a temporary one.
  StoreObject bad{"chair", "broken", Split::Train};
  REQUIRE_THROWS_WITH(store.write(bad, Mesh{}, renderer), Catch::Contains("no triangles"));
  CHECK_FALSE(fs::exists(dir / "chair" / "broken"));
  CHECK_FALSE(fs::exists(dir / "chair" / ".tmp-broken"));
  // index.json refuses to list an object that is not there.
  CHECK_THROWS_WITH(store.write_index({bad}, 5), Catch::Contains("not complete"));
}
