// 3D-R2N2's layout, as `nvs eval --data DIR` opens it. The scratch tree holds one airplane
// (ShapeNetRendering/02691156/a/rendering/{00,01}.png, 2 x 2 PNGs, and
// ShapeNetVox32/02691156/a/model.binvox); the input is its rendering_metadata.txt, and where
// it holds a NUL byte, what follows the first one is its renderings.txt (none otherwise: the
// folder's PNGs in name order).
#include <cstring>
#include <filesystem>

#include "fuzz_input.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/image.hpp"

NVS_FUZZ_TARGET(r2n2) {
  namespace fs = std::filesystem;
  static const fs::path rendering = [] {
    fs::path dir = nvs::fuzz::scratch() / "r2n2/ShapeNetRendering/02691156/a/rendering";
    fs::create_directories(dir);
    for (const char* name : {"00.png", "01.png"}) nvs::data::write_png(nvs::data::make_image(2, 2), dir / name);
    nvs::fuzz::write_file("r2n2/ShapeNetVox32/02691156/a/model.binvox", "");
    return dir;
  }();
  const char* bytes = reinterpret_cast<const char*>(data);
  const void* nul = std::memchr(bytes, 0, size);
  size_t metadata_size = nul ? size_t(static_cast<const char*>(nul) - bytes) : size;
  nvs::fuzz::write_file("r2n2/ShapeNetRendering/02691156/a/rendering/rendering_metadata.txt", bytes, metadata_size);
  std::error_code ec;
  if (nul) nvs::fuzz::write_file("r2n2/ShapeNetRendering/02691156/a/rendering/renderings.txt", bytes + metadata_size + 1, size - metadata_size - 1);
  else fs::remove(rendering / "renderings.txt", ec);
  nvs::fuzz::value_or_error([&] { nvs::data::Dataset::open(nvs::fuzz::scratch() / "r2n2"); });
}
