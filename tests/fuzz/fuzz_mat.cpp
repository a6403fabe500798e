// Pix3D's voxel.mat: MATLAB Level 5, plain or zlib-compressed.
#include "fuzz_input.hpp"
#include "trainer/data/mat_file.hpp"

NVS_FUZZ_TARGET(mat) {
  auto file = nvs::fuzz::write_file("voxel.mat", data, size);
  nvs::fuzz::value_or_error([&] { nvs::data::read_mat_voxels(file); });
}
