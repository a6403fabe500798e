// OBJ meshes, through the reader `nvs render` and `nvs voxelize` use.
#include "fuzz_input.hpp"
#include "trainer/data/mesh_io.hpp"

// An OBJ's mtllib may name model.mtl, which the scratch directory holds (Kd and a texture map).
NVS_FUZZ_TARGET(obj) {
  static const bool mtl = (nvs::fuzz::write_file("model.mtl", "newmtl red\nKd 1 0 0\nnewmtl tex\nmap_Kd view.png\n"), true);
  (void)mtl;
  auto file = nvs::fuzz::write_file("model.obj", data, size);
  nvs::fuzz::value_or_error([&] { nvs::data::read_mesh(file); });
}
