// The store writer and reader together: what `nvs data make` writes, Dataset::open reads back,
// and a failed object leaves nothing behind.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "support.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/file_io.hpp"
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

TEST_CASE("a directory reopened after a kill loses the dead writer's temporary files only", "[store]") {
  nvs::test::ScratchDir scratch("stale-temporaries");
  const fs::path dir = scratch.path;
  const pid_t dead = ::fork();  // a process that has exited and been reaped: its pid is free
  if (dead == 0) ::_exit(0);
  REQUIRE(dead > 0);
  ::waitpid(dead, nullptr, 0);
  // Temporary names as the writers make them: ".NAME.tmp-PID-N".
  const std::string of_dead = std::to_string(dead).append("-0"), of_live = std::to_string(::getppid()).append("-0");  // the parent: at work
  for (const std::string& name : std::vector<std::string>{".last.safetensors.tmp-" + of_dead, ".config.json.tmp-" + of_dead,
                                                          ".index.json.tmp-" + of_live, "notes.tmp-" + of_dead, ".x.tmp-abc", "config.json"})
    write_file_atomically(dir / name, "x");
  remove_stale_temporaries(dir);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  CHECK(left == std::vector<std::string>{".index.json.tmp-" + of_live, ".x.tmp-abc", "config.json", "notes.tmp-" + of_dead});
}

TEST_CASE("A directory held by one writer is refused to a second until the first lets go", "[store]") {
  nvs::test::ScratchDir scratch("directory-lock");
  {
    const DirectoryLock first(scratch.path, "nvs train");
    CHECK_THROWS_WITH(DirectoryLock(scratch.path, "nvs train"), Catch::Contains(": in use by another nvs train"));
    RenderOptions ro;
    ro.size = 16;
    CHECK_THROWS_WITH(StoreWriter(scratch.path, 11, ro, 16), Catch::Contains(": in use by another nvs data make"));
  }
  CHECK_NOTHROW(DirectoryLock(scratch.path, "nvs train"));
}
