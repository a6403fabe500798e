#include "image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <cstdint>
#include <cstring>
#include <system_error>

#include "engine/error.hpp"
#include "file_io.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

void paste_on_white(Image& dst, const Image& tile, int x, int y) {
  for (int ty = 0; ty < tile.height; ++ty)
    for (int tx = 0; tx < tile.width; ++tx) {
      if (x + tx < 0 || y + ty < 0 || x + tx >= dst.width || y + ty >= dst.height) continue;
      const uint8_t* s = tile.pixel(tx, ty);
      uint8_t* d = dst.pixel(x + tx, y + ty);
      for (int c = 0; c < 3; ++c) d[c] = uint8_t((s[c] * s[3] + 255 * (255 - s[3]) + 127) / 255);
      d[3] = 255;
    }
}

Image make_image(int width, int height) {
  Image im;
  im.width = width;
  im.height = height;
  im.rgba.assign(size_t(width) * height * 4, 0);
  return im;
}

Image read_image(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(path.string() + ": no such image file");
  // Only PNG and JPEG reach a decoder: cv::imread picks one by the content, and some it would
  // pick for a corrupt file abort the process (GDCM asserts on bytes that look like DICOM;
  // found by tests/fuzz/fuzz_png.cpp).
  const std::string bytes = read_file_bytes(path);
  const bool png = bytes.size() >= 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
  const bool jpeg = bytes.size() >= 3 && bytes.compare(0, 3, "\xff\xd8\xff") == 0;
  if (!png && !jpeg) throw Error(path.string() + ": not a PNG or JPEG image");
  if (bytes.size() > size_t(INT32_MAX)) throw Error(path.string() + ": over 2 GiB, too large an image");
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, int(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) throw Error(path.string() + ": not a readable image (corrupt, truncated or an unknown format)");
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  if (m.depth() != CV_8U) throw Error(path.string() + ": unsupported pixel depth (8 or 16 bits per channel expected)");
  cv::Mat rgba;
  switch (m.channels()) {
    case 1: cv::cvtColor(m, rgba, cv::COLOR_GRAY2RGBA); break;
    case 3: cv::cvtColor(m, rgba, cv::COLOR_BGR2RGBA); break;
    case 4: cv::cvtColor(m, rgba, cv::COLOR_BGRA2RGBA); break;
    default: throw Error(path.string() + ": unsupported channel count " + std::to_string(m.channels()));
  }
  Image im = make_image(rgba.cols, rgba.rows);
  for (int y = 0; y < rgba.rows; ++y) std::memcpy(im.pixel(0, y), rgba.ptr(y), size_t(rgba.cols) * 4);
  return im;
}

void write_png(const Image& image, const fs::path& path) {
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != size_t(image.width) * image.height * 4)
    throw Error(path.string() + ": cannot write an image of " + std::to_string(image.width) + "x" + std::to_string(image.height) + " with " +
                std::to_string(image.rgba.size()) + " bytes");
  cv::Mat rgba(image.height, image.width, CV_8UC4, const_cast<uint8_t*>(image.rgba.data()));
  cv::Mat bgra;
  cv::cvtColor(rgba, bgra, cv::COLOR_RGBA2BGRA);
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", bgra, bytes)) throw Error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace nvs::data
