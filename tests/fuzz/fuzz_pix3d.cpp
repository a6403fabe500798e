// Pix3D's pix3d.json, as `nvs eval --data pix3d.json` opens it. The scratch directory holds the
// files the seeds name: img/chair/000{1,2}.png, mask/chair/000{1,2}.png,
// model/chair/X/voxel.mat.
#include "fuzz_input.hpp"
#include "trainer/data/dataset.hpp"

NVS_FUZZ_TARGET(pix3d) {
  static const bool files = [] {
    for (const char* f : {"pix3d/img/chair/0001.png", "pix3d/mask/chair/0001.png", "pix3d/img/chair/0002.png",
                      "pix3d/mask/chair/0002.png", "pix3d/model/chair/X/voxel.mat"})
      nvs::fuzz::write_file(f, "");
    return true;
  }();
  (void)files;
  auto file = nvs::fuzz::write_file("pix3d/pix3d.json", data, size);
  nvs::fuzz::value_or_error([&] { nvs::data::Dataset::open(file); });
}
