// STL meshes, through the reader `nvs render` and `nvs voxelize` use.
#include "fuzz_input.hpp"
#include "trainer/data/mesh_io.hpp"

NVS_FUZZ_TARGET(stl) {
  auto file = nvs::fuzz::write_file("model.stl", data, size);
  nvs::fuzz::value_or_error([&] { nvs::data::read_mesh(file); });
}
