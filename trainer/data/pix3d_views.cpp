#include "pix3d_views.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <glm/gtc/constants.hpp>
#include <map>
#include <set>

#include "engine/error.hpp"
#include "image.hpp"
#include "store_format.hpp"
#include "views.hpp"
#include "voxel_files.hpp"
#include "voxels.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

float render_object_fraction() {
  const Camera camera;
  return float(1.0 / (2.0 * camera.distance * std::tan(camera.fov * glm::pi<double>() / 360.0)));
}

namespace {

// The photograph with its mask as alpha, cropped to the square centred on the mask's bounding
// box whose side the box's longer side is render_object_fraction() of (parts outside the
// photograph transparent), resized to size x size.
Image framed_view(const ObjectEntry& record, int size) {
  const Image photo = read_image(record.images.at(0));
  const Image mask = read_image(*record.mask);
  if (mask.width != photo.width || mask.height != photo.height)
    throw Error(record.mask->string() + ": the mask is " + std::to_string(mask.width) + "x" + std::to_string(mask.height) + ", its image (" +
                record.images[0].string() + ") " + std::to_string(photo.width) + "x" + std::to_string(photo.height));
  int x0 = mask.width, y0 = mask.height, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.pixel(x, y)[0] > 127) x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  if (x1 < 0) throw Error(record.mask->string() + ": the mask is empty (no pixel above 127)");
  const int longer = std::max(x1 - x0 + 1, y1 - y0 + 1);
  const int side = std::max(1, int(std::ceil(double(longer) / render_object_fraction())));
  const int left = (x0 + x1 + 1) / 2 - side / 2, top = (y0 + y1 + 1) / 2 - side / 2;
  cv::Mat crop(side, side, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  for (int y = std::max(0, top); y < std::min(photo.height, top + side); ++y)
    for (int x = std::max(0, left); x < std::min(photo.width, left + side); ++x) {
      const uint8_t* p = photo.pixel(x, y);
      crop.at<cv::Vec4b>(y - top, x - left) = cv::Vec4b(p[0], p[1], p[2], mask.pixel(x, y)[0]);
    }
  cv::Mat resized;
  cv::resize(crop, resized, cv::Size(size, size), 0, 0, side > size ? cv::INTER_AREA : cv::INTER_LINEAR);
  Image out = make_image(size, size);
  for (int y = 0; y < size; ++y) std::copy_n(resized.ptr<uint8_t>(y), size_t(size) * 4, out.pixel(0, y));
  return out;
}

}  // namespace

Pix3dViews prepare_pix3d_views(const Dataset& pix3d, int views, int image_size, int voxel_dim, const fs::path& dir) {
  if (pix3d.layout() != "pix3d") throw Error(pix3d.root().string() + ": not a Pix3D dataset (" + pix3d.layout() + ")");
  const std::span<const View> set = view_set(24).first(size_t(views));
  // The records of each 3D model, in the json's order, at the view each maps to.
  std::map<fs::path, std::map<int, const ObjectEntry*>> models;
  std::vector<fs::path> order;
  Pix3dViews out;
  for (const ObjectEntry& r : pix3d.objects()) {
    const ViewInfo& info = r.views.at(0);
    const int v = nearest_view(camera_position(View{info.azimuth, info.elevation}, info.distance), set);
    auto [it, fresh] = models.try_emplace(r.voxels);
    if (fresh) order.push_back(r.voxels);
    if (!it->second.emplace(v, &r).second) ++out.same_view;
  }
  std::set<std::pair<std::string, std::string>> ids;
  const Image blank = make_image(image_size, image_size);
  for (const fs::path& voxels : order) {
    const std::map<int, const ObjectEntry*>& at = models[voxels];
    if (at.size() < 2) {
      ++out.single_view;
      continue;
    }
    const ObjectEntry& first = *at.begin()->second;
    ObjectEntry e;
    e.category = first.category;
    e.id = voxels.parent_path().filename().string();
    for (int n = 2; e.id.empty() || !ids.emplace(e.category, e.id).second; ++n) e.id = voxels.parent_path().filename().string() + "-" + std::to_string(n);
    e.split = Split::Test;
    const fs::path object_dir = dir / e.category / e.id;
    fs::create_directories(object_dir);
    e.voxels = object_dir / store::kVoxelFile;
    write_binvox(resample(read_voxels(voxels), voxel_dim), e.voxels);
    e.available.assign(size_t(views), 0);
    for (int v = 0; v < views; ++v) {
      auto it = at.find(v);
      const fs::path image = object_dir / store::view_image_name(v);
      write_png(it == at.end() ? blank : framed_view(*it->second, image_size), image);
      e.images.push_back(image);
      ViewInfo info;
      info.azimuth = set[size_t(v)].azimuth, info.elevation = set[size_t(v)].elevation, info.view_index = v;
      if (it != at.end()) e.available[size_t(v)] = 1, info = it->second->views[0], info.view_index = v, ++out.photographs;
      e.views.push_back(info);
    }
    out.objects.push_back(std::move(e));
  }
  return out;
}

}  // namespace nvs::data
