// 3D-R2N2's renderings and voxels (Choy et al. 2016, as Pix2Vox reads them):
//   ShapeNetRendering/<synset>/<id>/rendering/{renderings.txt, rendering_metadata.txt, 00.png ..}
//   ShapeNetVox32/<synset>/<id>/model.binvox
// rendering_metadata.txt has one line per image, "azimuth elevation in-plane distance-ratio fov".
// R2N2 rendered each object from 24 random viewpoints with its own camera conventions: the
// angles and the distance ratio (a fraction of R2N2's maximum camera distance, not object
// units) are kept in ViewInfo as given, and no image is one of our views (view_index -1).
#include <algorithm>
#include <cmath>

#include "dataset.hpp"
#include "engine/error.hpp"
#include "file_io.hpp"
#include "image.hpp"
#include "json_file.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

// The non-empty lines of a small text file, each with its line number in the file.
struct NumberedLine {
  size_t number;
  std::string text;
};
static std::vector<NumberedLine> read_lines(const fs::path& file) {
  const std::string text = read_file_bytes(file);
  TextLines in(text);
  std::vector<NumberedLine> lines;
  for (std::string_view line; in.next(line);)
    if (line.find_first_not_of(" \t") != std::string_view::npos) lines.push_back({in.number(), std::string(line)});
  return lines;
}

static std::vector<ViewInfo> read_metadata(const fs::path& file) {
  std::vector<ViewInfo> views;
  for (const auto& [number, line] : read_lines(file)) {
    auto words = split_words(line);
    float v[5];
    bool ok = words.size() == 5;
    for (size_t i = 0; ok && i < 5; ++i) ok = parse_float(words[i], v[i]) && std::isfinite(v[i]);
    if (!ok)
      throw Error(file.string() + ": line " + std::to_string(number) + ": 5 finite numbers expected (azimuth elevation in-plane distance-ratio fov)");
    views.push_back(ViewInfo{v[0], v[1], v[3], v[4], -1});
  }
  return views;
}

// The images in view order: renderings.txt where there is one, else the folder's NN.png sorted.
static std::vector<fs::path> rendering_images(const fs::path& rendering_dir) {
  std::vector<fs::path> images;
  fs::path list = rendering_dir / "renderings.txt";
  std::error_code ec;
  if (fs::exists(list, ec)) {
    for (const auto& [number, line] : read_lines(list)) {
      size_t begin = line.find_first_not_of(" \t"), end = line.find_last_not_of(" \t");
      std::string name = line.substr(begin, end + 1 - begin);
      const std::string where = list.string() + ": line " + std::to_string(number);
      if (!is_plain_name(name)) throw Error(where + ": " + quote(name) + " is not a plain file name");
      fs::path image = rendering_dir / name;
      if (!fs::is_regular_file(image, ec)) throw Error(where + ": " + quote(image.string(), 4096) + " missing");
      images.push_back(image);
    }
    return images;
  }
  for (const auto& e : fs::directory_iterator(rendering_dir))
    if (e.is_regular_file() && e.path().extension() == ".png") images.push_back(e.path());
  std::sort(images.begin(), images.end());
  return images;
}

static std::vector<fs::path> sorted_subdirs(const fs::path& dir) {
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

Dataset Dataset::open_r2n2(const fs::path& rendering_root, const fs::path& voxel_root) {
  std::error_code ec;
  for (const auto* root : {&rendering_root, &voxel_root})
    if (!fs::is_directory(*root, ec)) throw Error(root->string() + ": no such directory");
  Dataset d;
  d.layout_ = "r2n2";
  d.root_ = rendering_root;
  try {
    for (const auto& synset_dir : sorted_subdirs(rendering_root)) {
      auto category = category_for_synset(synset_dir.filename().string());
      if (!category) continue;  // not one of the 13 categories
      for (const auto& object_dir : sorted_subdirs(synset_dir)) {
        ObjectEntry entry;
        entry.category = std::string(*category);
        entry.id = object_dir.filename().string();
        entry.voxels = voxel_root / synset_dir.filename() / entry.id / "model.binvox";
        fs::path rendering_dir = object_dir / "rendering";
        if (!fs::is_regular_file(entry.voxels, ec) || !fs::is_directory(rendering_dir, ec)) continue;  // not in both trees
        fs::path metadata = rendering_dir / "rendering_metadata.txt";
        entry.views = read_metadata(metadata);
        entry.images = rendering_images(rendering_dir);
        if (entry.images.size() != entry.views.size())
          throw Error(metadata.string() + ": " + std::to_string(entry.views.size()) + " views for " + std::to_string(entry.images.size()) + " images");
        if (entry.views.empty()) throw Error(metadata.string() + ": no views");
        if (d.view_count_ == 0) d.view_count_ = int(entry.views.size());
        if (entry.views.size() != size_t(d.view_count_))
          throw Error(metadata.string() + ": " + std::to_string(entry.views.size()) + " views, the objects before it have " + std::to_string(d.view_count_));
        entry.split = split_for(entry.category, entry.id);
        d.objects_.push_back(std::move(entry));
      }
    }
  } catch (const fs::filesystem_error& e) {
    throw Error(e.path1().string() + ": cannot list: " + e.code().message());
  }
  if (d.objects_.empty())
    throw Error(rendering_root.string() + ": no object of the 13 ShapeNet categories has both renderings there and a model.binvox in " + voxel_root.string());
  // R2N2 renders every image at the same size (137 x 137): the first one tells it.
  Image first = read_image(d.objects_.front().images.front());
  d.image_size_ = first.width == first.height ? first.width : 0;
  return d;
}

}  // namespace nvs::data
