#pragma once
// 8-bit RGBA images in host memory (top row first), and PNG files through OpenCV. Every
// failure is an nvs::Error naming the file and what is wrong with it.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace nvs::data {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, row-major, top row first

  uint8_t* pixel(int x, int y) { return rgba.data() + (size_t(y) * width + x) * 4; }
  const uint8_t* pixel(int x, int y) const { return rgba.data() + (size_t(y) * width + x) * 4; }
};

Image make_image(int width, int height);  // transparent black
// Composites `tile` (straight alpha) onto white into `dst` with its top-left at (x, y), opaque;
// what falls outside `dst` is dropped. Figures and previews are built this way.
void paste_on_white(Image& dst, const Image& tile, int x, int y);
// A PNG or JPEG image (by its signature; OpenCV decodes it); grey and RGB become RGBA with alpha 255.
Image read_image(const std::filesystem::path& path);
// PNG with alpha, written atomically (write_file_atomically).
void write_png(const Image& image, const std::filesystem::path& path);

}  // namespace nvs::data
