// Each rendered view's silhouette against the projection of the object's 32^3 voxel grid from
// the same camera (the grid rendered as cubes through the same renderer): the renderer, the
// voxelizer and the procedural shapes agree on where the object is, in every view of the sphere.
//
// At 32^3 a cell is about 2 pixels of a 128 px view (the unit cube spans 62 px at distance 1.8,
// 60 degrees), and cubes project wider than the smooth surface they approximate (a voxelized
// sphere of radius 0.4 reaches IoU 0.94, no more); a thin part (a rifle seen end-on, a lamp's
// arm) is one or two cells wide and its silhouette can be off by half a cell on each side. The
// pixels are not what costs: rendered at 512 px the 32^3 figures are the same (bench/RESULTS.md). So at 32^3 the check is the mean over views (above 0.9) and every view
// above 0.6 -- a grid mirrored, transposed or shifted against the mesh is far below that (the
// mirrored grid is checked) -- and at 128^3, where a cell is half a pixel, IoU above 0.9 in 95%
// of the views. (Both go through the same camera: data_render_test.cpp checks the camera itself.)
// The figures are printed per category too: airplanes' wings and rifles' barrels, a cell or two
// thick, are where the 32^3 staircase costs most (at 32^3 hardly a view of either clears 0.9; a
// binvox-style fill that also marks the cells the surface passes through is further off still,
// as it widens every thin part by up to a cell).
#include <algorithm>
#include <cstdio>
#include <numeric>

#include "support.hpp"
#include "trainer/data/renderer.hpp"
#include "trainer/data/shapes.hpp"
#include "trainer/data/voxels.hpp"

using namespace nvs::data;

namespace {

double silhouette_iou(const Image& a, const Image& b) {
  size_t both = 0, either = 0;
  for (size_t i = 3; i < a.rgba.size(); i += 4) {
    bool p = a.rgba[i] >= 128, q = b.rgba[i] >= 128;
    both += p && q;
    either += p || q;
  }
  return either ? double(both) / double(either) : 1;
}

VoxelGrid mirrored_front_to_back(const VoxelGrid& g) {
  VoxelGrid m = g;
  for (int x = 0; x < g.dim; ++x)
    for (int y = 0; y < g.dim; ++y)
      for (int z = 0; z < g.dim; ++z) m.occupied[m.index(x, y, z)] = g.occupied[g.index(x, y, g.dim - 1 - z)];
  return m;
}

struct SilhouetteStats {
  double mean = 0, above = 0, worst = 1, mirrored_mean = 0;  // above: fraction of views with IoU > 0.9
  std::string worst_at;
};

// Two objects of every category, all 24 views: mesh silhouettes against those of its grid.
SilhouetteStats silhouettes(Renderer& gpu, int dim, bool with_mirrored) {
  auto views = view_set(24);
  std::vector<double> ious;
  SilhouetteStats st;
  auto above = [](const std::vector<double>& x) { return double(std::count_if(x.begin(), x.end(), [](double v) { return v > 0.9; })) / double(x.size()); };
  auto mean = [](const std::vector<double>& x) { return std::accumulate(x.begin(), x.end(), 0.0) / double(x.size()); };
  std::printf("silhouette IoU of mesh and %d^3 voxel grid, 24 views of 2 objects per category:\n", dim);
  for (auto category : categories()) {
    std::vector<double> cat;
    for (uint64_t index : {0u, 1u}) {
      Mesh mesh = make_shape(category, index, 7);
      VoxelGrid grid = voxelize(mesh, dim);
      auto shaded = gpu.render(mesh, views);
      auto cubes = gpu.render(voxel_mesh(grid), views);
      std::vector<Image> mirrored;
      if (with_mirrored) mirrored = gpu.render(voxel_mesh(mirrored_front_to_back(grid)), views);
      for (size_t v = 0; v < views.size(); ++v) {
        cat.push_back(silhouette_iou(shaded[v], cubes[v]));
        if (with_mirrored) st.mirrored_mean += silhouette_iou(shaded[v], mirrored[v]);
        if (cat.back() < st.worst) st.worst = cat.back(), st.worst_at = std::string(category) + " " + std::to_string(index) + " view " + std::to_string(v);
      }
    }
    std::printf("  %-10s mean %.3f, %3.0f%% above 0.9\n", std::string(category).c_str(), mean(cat), 100 * above(cat));
    ious.insert(ious.end(), cat.begin(), cat.end());
  }
  st.mean = mean(ious);
  st.mirrored_mean /= double(ious.size());
  st.above = above(ious);
  std::printf("  all %zu views: mean %.3f, %.1f%% above 0.9, worst %.3f (%s)\n", ious.size(), st.mean, 100 * st.above, st.worst,
              st.worst_at.c_str());
  if (with_mirrored) std::printf("  the grid mirrored front to back: mean %.3f\n", st.mirrored_mean);
  return st;
}

}  // namespace

TEST_CASE("each view's silhouette matches the projection of the object's voxel grid", "[render]") {
  Renderer gpu(nvs::test::context(), RenderOptions{});  // 128 px, as the dataset
  SilhouetteStats at32 = silhouettes(gpu, 32, true);
  CHECK(at32.mean > 0.9);
  CHECK(at32.worst > 0.6);
  CHECK(at32.mirrored_mean < at32.mean - 0.1);  // the check tells a wrong grid from a right one
  // With cells half a pixel wide the staircase no longer matters: nearly every view agrees.
  SilhouetteStats at128 = silhouettes(gpu, 128, false);
  CHECK(at128.above >= 0.95);
  CHECK(at128.worst > 0.8);
}
