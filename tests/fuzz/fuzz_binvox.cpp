// binvox (our store, R2N2's ShapeNetVox32): header, run-length data.
#include "fuzz_input.hpp"
#include "trainer/data/voxels.hpp"

NVS_FUZZ_TARGET(binvox) {
  auto file = nvs::fuzz::write_file("model.binvox", data, size);
  nvs::fuzz::value_or_error([&] { nvs::data::read_binvox(file); });
}
