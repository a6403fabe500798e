// Images: a view, a user's photograph for `nvs select`, a Pix3D image or mask.
#include "fuzz_input.hpp"
#include "trainer/data/image.hpp"

NVS_FUZZ_TARGET(png) {
  auto file = nvs::fuzz::write_file("view.png", data, size);
  nvs::fuzz::value_or_error([&] { nvs::data::read_image(file); });
}
