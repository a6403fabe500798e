// Splits, the ShapeNet synset table, layout detection, and our own store (store_format.hpp).
// R2N2 and Pix3D are read in r2n2.cpp and pix3d.cpp.
#include "dataset.hpp"

#include <array>
#include <cmath>
#include <map>
#include <utility>

#include "engine/error.hpp"
#include "json_file.hpp"
#include "seeded_random.hpp"
#include "store_format.hpp"
#include "views.hpp"

namespace nvs::data {

namespace fs = std::filesystem;
using json = nlohmann::json;

const char* split_name(Split s) {
  switch (s) {
    case Split::Train: return "train";
    case Split::Val: return "val";
    case Split::Test: return "test";
  }
  return "?";
}

Split parse_split(std::string_view name) {
  if (name == "train") return Split::Train;
  if (name == "val") return Split::Val;
  if (name == "test") return Split::Test;
  throw Error("unknown split " + quote(name) + " (train, val or test expected)");
}

uint64_t object_hash(std::string_view category, std::string_view id) {
  return mix64(fnv1a(id, fnv1a("/", fnv1a(category))));
}

Split split_for(std::string_view category, std::string_view id, double train, double val) {
  if (!(train >= 0 && val >= 0 && train + val <= 1.0))
    throw Error("split fractions train " + std::to_string(train) + ", val " + std::to_string(val) + ": each in [0, 1], summing to at most 1");
  double u = double(object_hash(category, id) >> 11) * 0x1p-53;  // uniform in [0, 1)
  if (u < train) return Split::Train;
  if (u < train + val) return Split::Val;
  return Split::Test;
}

static constexpr std::array<std::pair<std::string_view, std::string_view>, 13> kSynsets = {{
    {"02691156", "airplane"}, {"02828884", "bench"}, {"02933112", "cabinet"}, {"02958343", "car"},
    {"03001627", "chair"}, {"03211117", "display"}, {"03636649", "lamp"}, {"03691459", "speaker"},
    {"04090263", "rifle"}, {"04256520", "sofa"}, {"04379243", "table"}, {"04401088", "telephone"},
    {"04530566", "watercraft"},
}};

std::optional<std::string_view> category_for_synset(std::string_view synset) {
  for (const auto& [s, c] : kSynsets)
    if (s == synset) return c;
  return std::nullopt;
}

std::optional<std::string_view> synset_for_category(std::string_view category) {
  for (const auto& [s, c] : kSynsets)
    if (c == category) return s;
  return std::nullopt;
}

std::vector<const ObjectEntry*> Dataset::split(Split s) const {
  std::vector<const ObjectEntry*> out;
  for (const auto& o : objects_)
    if (o.split == s) out.push_back(&o);
  return out;
}

std::vector<ObjectEntry> Dataset::split_with_views(Split s, int views) const {
  std::vector<ObjectEntry> out;
  for (const ObjectEntry* e : split(s)) {
    ObjectEntry o = *e;
    o.images.resize(size_t(views));
    o.views.resize(size_t(views));
    out.push_back(std::move(o));
  }
  return out;
}

Dataset Dataset::open(const fs::path& root) {
  std::error_code ec;
  if (fs::is_directory(root, ec)) {
    if (fs::exists(root / store::kIndexFile, ec)) return open_store(root);
    if (fs::is_directory(root / "ShapeNetRendering", ec) && fs::is_directory(root / "ShapeNetVox32", ec))
      return open_r2n2(root / "ShapeNetRendering", root / "ShapeNetVox32");
    if (fs::exists(root / "pix3d.json", ec)) return open_pix3d(root / "pix3d.json");
    throw Error(root.string() + ": not a dataset: looked for index.json (our store), ShapeNetRendering/ with ShapeNetVox32/ (R2N2) and pix3d.json (Pix3D)");
  }
  if (fs::is_regular_file(root, ec) && root.extension() == ".json")
    return root.filename() == store::kIndexFile ? open_store(root.parent_path()) : open_pix3d(root);
  if (!fs::exists(root, ec)) throw Error(root.string() + ": no such file or directory");
  throw Error(root.string() + ": not a dataset: a directory (our store, R2N2) or a Pix3D .json file expected");
}

// views.json of one object: exactly `view_count` views in view order, each an existing image.
static void read_views(const fs::path& object_dir, int view_count, ObjectEntry& entry) {
  fs::path file = object_dir / store::kViewsFile;
  json doc = read_json_file(file);
  const json& views = json_array(doc, "views", file.string());
  if (views.size() != size_t(view_count))
    throw Error(file.string() + ": " + std::to_string(views.size()) + " views, the dataset has " + std::to_string(view_count));
  auto table = view_set(view_count);
  for (int i = 0; i < view_count; ++i) {
    const json& v = views[size_t(i)];
    std::string where = file.string() + ": view " + std::to_string(i);
    ViewInfo info;
    info.view_index = json_int(v, "index", where);
    if (info.view_index != i) throw Error(where + ": index " + std::to_string(info.view_index) + ", expected " + std::to_string(i) + " (views are listed in view order)");
    info.azimuth = float(json_number(v, "azimuth", where));
    info.elevation = float(json_number(v, "elevation", where));
    info.distance = float(json_number(v, "distance", where));
    info.fov = float(json_number(v, "fov", where));
    const View& expected = table[size_t(i)];
    if (std::fabs(info.azimuth - expected.azimuth) > 1e-3f || std::fabs(info.elevation - expected.elevation) > 1e-3f)
      throw Error(where + ": azimuth " + std::to_string(info.azimuth) + ", elevation " + std::to_string(info.elevation) + " are not view " +
                  std::to_string(i) + " of the " + std::to_string(view_count) + "-view set");
    const std::string& image = json_string(v, "image", where);
    if (!is_plain_name(image)) throw Error(where + ": image " + quote(image) + " is not a plain file name");
    fs::path image_path = object_dir / image;
    std::error_code ec;
    if (!fs::is_regular_file(image_path, ec)) throw Error(where + ": image " + image_path.string() + " missing");
    entry.images.push_back(image_path);
    entry.views.push_back(info);
  }
}

Dataset Dataset::open_store(const fs::path& dir) {
  fs::path index_file = dir / store::kIndexFile;
  const std::string index_name = index_file.string();
  json index = read_json_file(index_file);
  if (!index.is_object()) throw Error(index_name + ": not a JSON object");
  const std::string& format = json_string(index, "format", index_name);
  if (format != store::kFormat) throw Error(index_name + ": format " + quote(format) + ", expected '" + store::kFormat + "'");
  int version = json_int(index, "version", index_name);
  if (version != store::kVersion)
    throw Error(index_name + ": version " + std::to_string(version) + ", this program reads version " + std::to_string(store::kVersion));

  Dataset d;
  d.layout_ = "nvs";
  d.root_ = dir;
  d.view_count_ = json_int(index, "views", index_name);
  if (d.view_count_ != 11 && d.view_count_ != 24) throw Error(index_name + ": views " + std::to_string(d.view_count_) + ", 11 or 24 expected");
  d.image_size_ = json_int(index, "image_size", index_name);
  if (d.image_size_ <= 0) throw Error(index_name + ": image_size " + std::to_string(d.image_size_) + " is not positive");

  const json& objects = json_array(index, "objects", index_name);
  std::map<std::pair<std::string, std::string>, size_t> seen;
  std::vector<std::string> missing;
  for (size_t n = 0; n < objects.size(); ++n) {
    const json& o = objects[n];
    std::string where = index_name + ": object " + std::to_string(n);
    ObjectEntry entry;
    entry.category = json_string(o, "category", where);
    entry.id = json_string(o, "id", where);
    if (!is_plain_name(entry.category)) throw Error(where + ": category " + quote(entry.category) + " is not a plain name");
    if (!is_plain_name(entry.id)) throw Error(where + ": id " + quote(entry.id) + " is not a plain name");
    try {
      entry.split = parse_split(json_string(o, "split", where));
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
    auto [it, fresh] = seen.emplace(std::make_pair(entry.category, entry.id), n);
    if (!fresh) throw Error(where + ": " + entry.category + "/" + entry.id + " is listed already as object " + std::to_string(it->second));
    fs::path object_dir = dir / entry.category / entry.id;
    std::error_code ec;
    if (!fs::is_directory(object_dir, ec)) {
      missing.push_back(entry.category + "/" + entry.id);
      continue;
    }
    entry.voxels = object_dir / store::kVoxelFile;
    if (!fs::is_regular_file(entry.voxels, ec)) throw Error(where + ": " + entry.voxels.string() + " missing");
    read_views(object_dir, d.view_count_, entry);
    d.objects_.push_back(std::move(entry));
  }
  if (!missing.empty()) {
    std::string names;
    for (size_t i = 0; i < missing.size() && i < 5; ++i) names += (i ? ", " : "") + missing[i];
    if (missing.size() > 5) names += ", ...";
    throw Error(index_name + ": " + std::to_string(missing.size()) + " listed object(s) missing on disk (a half-made or moved dataset): " + names);
  }
  return d;
}

}  // namespace nvs::data
