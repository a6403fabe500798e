// Data benchmarks: the renderer on generated meshes (every view of an object in one
// submission, as `nvs data make` renders them) against the CPU reference rasteriser in the
// same run, and the voxelizer.
#include <cstdio>

#include "bench.hpp"
#include "trainer/data/render_reference.hpp"
#include "trainer/data/renderer.hpp"
#include "trainer/data/shapes.hpp"
#include "trainer/data/voxels.hpp"

namespace nvs::bench {

void data_benchmarks(Suite& s) {
  using namespace nvs::data;
  // One object of each of a few categories, a mix of thin and bulky, textured and plain.
  std::vector<Mesh> meshes;
  size_t triangles = 0;
  for (const char* c : {"airplane", "chair", "car", "lamp", "table", "watercraft"}) {
    meshes.push_back(make_shape(c, 0, 0));
    triangles += meshes.back().triangles();
  }
  char shape[96];
  if (s.wanted("render", "forward")) {
    RenderOptions opt;  // 128 px, 4x MSAA: the dataset default
    Renderer renderer(s.context(), opt);
    auto views = view_set(11);
    const double ms = median_ms(s.options().runs, [&] {
      for (const Mesh& m : meshes) renderer.render(m, views);
    });
    const double ref_ms = median_ms(s.options().runs, [&] {
      for (const Mesh& m : meshes) render_reference(m, views, opt);
    });
    std::snprintf(shape, sizeof shape, "%zu meshes (%zu triangles) x 11 views, %d px, %d samples", meshes.size(), triangles, opt.size,
                  renderer.samples());
    Result r{"render", "forward", shape, ms, s.options().runs};
    const double views_done = double(meshes.size() * views.size());
    r.extra["views_per_s"] = views_done / ms * 1e3;
    r.reference = Reference{"cpu reference rasteriser (1 thread)", ref_ms};
    r.extra["reference_views_per_s"] = views_done / ref_ms * 1e3;
    r.target = Target{"views_per_s", 200};  // issue 4's floor on lavapipe
    s.add(std::move(r));
  }
  if (s.wanted("voxelize", "forward")) {
    const double ms = median_ms(s.options().runs, [&] {
      for (const Mesh& m : meshes) voxelize(m, 32);
    });
    std::snprintf(shape, sizeof shape, "%zu meshes (%zu triangles), 32^3", meshes.size(), triangles);
    Result r{"voxelize", "forward", shape, ms, s.options().runs};
    r.extra["objects_per_s"] = double(meshes.size()) / ms * 1e3;
    s.add(std::move(r));
  }
}

}  // namespace nvs::bench
