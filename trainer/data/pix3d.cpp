// Pix3D (Sun et al. 2018): pix3d.json, an array with one record per real photograph:
//   {"img": "img/chair/0001.png", "mask": "mask/chair/0001.png", "category": "chair",
//    "voxel": "model/chair/IKEA_X/voxel.mat", "cam_position": [x, y, z], "focal_length": 35.0,
//    "img_size": [w, h], "bbox": [...], "truncated": false, "occluded": false, ...}
// Paths are relative to the json's directory. Each record becomes one test object with one
// view: the camera position (in the model's frame) gives its azimuth, elevation and distance
// in our convention (views.hpp) and the nearest of the 11 views the model chooses among.
#include <algorithm>
#include <cmath>
#include <glm/gtc/constants.hpp>
#include <map>

#include "dataset.hpp"
#include "engine/error.hpp"
#include "json_file.hpp"
#include "views.hpp"

namespace nvs::data {

namespace fs = std::filesystem;
using json = nlohmann::json;

static constexpr double kDegrees = 180.0 / glm::pi<double>();

// position = d (cos e sin a, sin e, cos e cos a)  =>  a = atan2(x, z), e = asin(y / d).
static ViewInfo view_from_camera(glm::vec3 p) {
  double d = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
  double azimuth = std::atan2(double(p.x), double(p.z)) * kDegrees;
  if (azimuth < 0) azimuth += 360.0;
  ViewInfo v;
  v.azimuth = float(azimuth);
  v.elevation = float(std::asin(std::clamp(double(p.y) / d, -1.0, 1.0)) * kDegrees);
  v.distance = float(d);
  v.view_index = nearest_view(p, view_set(11));
  return v;
}

static glm::vec3 camera_position_of(const json& record, const std::string& where) {
  auto it = record.find("cam_position");
  bool ok = it != record.end() && it->is_array() && it->size() == 3;
  for (size_t i = 0; ok && i < 3; ++i) ok = (*it)[i].is_number() && std::isfinite((*it)[i].get<double>());
  if (!ok) throw Error(where + ": 'cam_position' missing or not 3 numbers");
  glm::vec3 p((*it)[0].get<float>(), (*it)[1].get<float>(), (*it)[2].get<float>());
  if (p.x == 0 && p.y == 0 && p.z == 0) throw Error(where + ": 'cam_position' is the origin (no viewing direction)");
  return p;
}

Dataset Dataset::open_pix3d(const fs::path& json_file) {
  const std::string file = json_file.string();
  json records = read_json_file(json_file);
  if (!records.is_array()) throw Error(file + ": not a JSON array of records");
  fs::path root = json_file.parent_path();

  Dataset d;
  d.layout_ = "pix3d";
  d.root_ = root;
  d.view_count_ = 1;
  d.image_size_ = 0;  // photographs of every size
  std::map<std::pair<std::string, std::string>, size_t> seen;
  for (size_t n = 0; n < records.size(); ++n) {
    const json& r = records[n];
    std::string where = file + ": record " + std::to_string(n);
    if (!r.is_object()) throw Error(where + ": not a JSON object");
    // Checked and joined to the json's directory: a record must not name files outside it.
    auto existing = [&](const char* key) {
      fs::path p = root / relative_inside(json_string(r, key, where), key, where);
      std::error_code ec;
      if (!fs::is_regular_file(p, ec)) throw Error(where + ": '" + key + "' file " + quote(p.string(), 4096) + " missing");
      return p;
    };
    ObjectEntry entry;
    entry.category = json_string(r, "category", where);
    if (!is_plain_name(entry.category)) throw Error(where + ": category " + quote(entry.category) + " is not a plain name");
    fs::path image = existing("img");
    entry.id = image.stem().string();
    entry.images = {image};
    entry.mask = existing("mask");
    entry.voxels = existing("voxel");
    entry.split = Split::Test;
    ViewInfo view = view_from_camera(camera_position_of(r, where));
    // Pix3D's focal length is in mm on Blender's 32 mm sensor, across the image's longer side.
    if (auto f = r.find("focal_length"); f != r.end() && f->is_number() && f->get<double>() > 0)
      view.fov = float(2.0 * std::atan(16.0 / f->get<double>()) * kDegrees);
    entry.views = {view};
    auto [it, fresh] = seen.emplace(std::make_pair(entry.category, entry.id), n);
    if (!fresh) throw Error(where + ": image " + quote(entry.category + "/" + entry.id) + " is listed already by record " + std::to_string(it->second));
    d.objects_.push_back(std::move(entry));
  }
  return d;
}

}  // namespace nvs::data
