#pragma once
// One interface over every dataset layout the trainer reads:
// - our store (written by `nvs data make`): DIR/index.json, DIR/<category>/<id>/{model.obj,
//   model.mtl, model_texN.png, model.binvox, NN.png, views.json};
// - R2N2's ShapeNetRendering/<synset>/<id>/rendering/{NN.png, rendering_metadata.txt} with
//   ShapeNetVox32/<synset>/<id>/model.binvox;
// - Pix3D's pix3d.json (img, mask, voxel, category, cam_position, bbox ...), one entry per
//   image, each mapped to the nearest of our views by its cam_position.
// ShapeNetCore OBJ folders are not read directly: `nvs data make --shapenet` renders and
// voxelizes them into our store on the way in.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace nvs::data {

enum class Split { Train, Val, Test };
const char* split_name(Split s);
Split parse_split(std::string_view name);  // "train" | "val" | "test"; throws otherwise
// A number for an object fixed by its name, "category/id" (FNV-1a, then mix64): the same on
// every machine and in every run.
uint64_t object_hash(std::string_view category, std::string_view id);
// Stable split of an object by a hash of (category, id): 70/10/20 unless told otherwise.
Split split_for(std::string_view category, std::string_view id, double train = 0.7, double val = 0.1);

struct ViewInfo {
  float azimuth = 0, elevation = 0, distance = 0, fov = 0;  // degrees; distance in object units
  int view_index = -1;  // index in view_set(views) where the image is one of our views
};

struct ObjectEntry {
  std::string category;  // our category name (airplane ...), also for ShapeNet synset ids
  std::string id;
  Split split = Split::Train;
  std::filesystem::path voxels;               // binvox (or Pix3D's .mat)
  std::vector<std::filesystem::path> images;  // one per view, in view order
  std::vector<ViewInfo> views;                // same length as images
  std::optional<std::filesystem::path> mask;  // Pix3D: the object's mask
  // Per view, whether it has an image (Pix3D's photographs cover some views of a model only,
  // pix3d_views.hpp); empty: every view has one.
  std::vector<uint8_t> available;
};

class Dataset {
 public:
  // Detects the layout of `root`: a directory with index.json (our store), a directory with
  // ShapeNetRendering/ and ShapeNetVox32/ (R2N2), or a pix3d.json file or a directory holding one.
  static Dataset open(const std::filesystem::path& root);
  static Dataset open_store(const std::filesystem::path& dir);
  static Dataset open_r2n2(const std::filesystem::path& rendering_root, const std::filesystem::path& voxel_root);
  static Dataset open_pix3d(const std::filesystem::path& json_file);

  const std::string& layout() const { return layout_; }  // "nvs" | "r2n2" | "pix3d"
  const std::filesystem::path& root() const { return root_; }
  int view_count() const { return view_count_; }  // views per object (11 or 24 for ours; 24 R2N2; 1 Pix3D)
  int image_size() const { return image_size_; }  // 0 when images differ in size (Pix3D)
  const std::vector<ObjectEntry>& objects() const { return objects_; }
  std::vector<const ObjectEntry*> split(Split s) const;
  // The split's objects with their first `views` views only: a model's view set is the first
  // entries of the view table (views.hpp), whichever set the dataset was made with.
  std::vector<ObjectEntry> split_with_views(Split s, int views) const;

 private:
  std::string layout_;
  std::filesystem::path root_;
  int view_count_ = 0, image_size_ = 0;
  std::vector<ObjectEntry> objects_;
};

// ShapeNet synset id <-> our category name (02691156 <-> airplane ...); nullopt if not one of
// the 13.
std::optional<std::string_view> category_for_synset(std::string_view synset);
std::optional<std::string_view> synset_for_category(std::string_view category);

}  // namespace nvs::data
