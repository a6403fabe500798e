#pragma once
// Writes objects into our dataset store (store_format.hpp): each object's directory is made
// under a temporary name and renamed into place when complete, so a killed run never leaves
// half an object, and a rerun skips the objects already there.
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dataset.hpp"
#include "file_io.hpp"
#include "mesh.hpp"
#include "renderer.hpp"
#include "views.hpp"

namespace nvs::data {

struct StoreObject {
  std::string category, id;
  Split split = Split::Train;
};

class StoreWriter {
 public:
  // `views`: 11 or 24. Makes `dir` if needed and holds it (DirectoryLock) while it lives;
  // throws nvs::Error if it cannot be written, another process writes it, or it holds a store
  // made with other views, image size or voxel size.
  StoreWriter(std::filesystem::path dir, int views, const RenderOptions& render, int voxel_dim);

  std::filesystem::path object_dir(const StoreObject& o) const;
  bool complete(const StoreObject& o) const;  // its directory is in place
  // Voxelizes, renders and writes one object (the mesh normalised to the unit cube); returns
  // the seconds spent rendering. On failure nothing of the object is left behind.
  double write(const StoreObject& o, const Mesh& mesh, Renderer& renderer) const;
  // index.json listing `objects` (each must be complete), written atomically.
  void write_index(const std::vector<StoreObject>& objects, uint64_t seed) const;

 private:
  std::filesystem::path dir_;
  int views_, voxel_dim_;
  RenderOptions render_;
  std::unique_ptr<DirectoryLock> lock_;
};

// One object's rendered views as the store holds them: NN.png and views.json in `dir`.
void write_views(const std::filesystem::path& dir, const std::vector<Image>& images, std::span<const View> views, const Camera& camera);

}  // namespace nvs::data
