#include "store_writer.hpp"

#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "engine/error.hpp"
#include "file_io.hpp"
#include "json_file.hpp"
#include "mesh_io.hpp"
#include "store_format.hpp"
#include "voxels.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

void write_views(const fs::path& dir, const std::vector<Image>& images, std::span<const View> views, const Camera& camera) {
  nlohmann::json list = nlohmann::json::array();
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string name = store::view_image_name(int(i));
    write_png(images[i], dir / name);
    list.push_back({{"index", i},
                    {"azimuth", views[i].azimuth},
                    {"elevation", views[i].elevation},
                    {"distance", camera.distance},
                    {"fov", camera.fov},
                    {"image", name}});
  }
  write_file_atomically(dir / store::kViewsFile, nlohmann::json{{"views", list}}.dump(1) + "\n");
}

StoreWriter::StoreWriter(fs::path dir, int views, const RenderOptions& render, int voxel_dim)
    : dir_(std::move(dir)), views_(views), voxel_dim_(voxel_dim), render_(render) {
  view_set(views_);  // throws for a count other than 11 or 24
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) throw Error(dir_.string() + ": cannot create the dataset directory (" + ec.message() + ")");
  if (::access(dir_.c_str(), W_OK) != 0) throw Error(dir_.string() + ": the dataset directory is not writable");
  lock_ = std::make_unique<DirectoryLock>(dir_, "nvs data make");
  remove_stale_temporaries(dir_);  // a killed run's half-written index.json
  // Objects already there are kept, so they must have been made as this run would make them.
  const fs::path index = dir_ / store::kIndexFile;
  if (fs::exists(index)) {
    const nlohmann::json j = read_json_file(index);
    const std::string where = index.string();
    const int had_views = json_int(j, "views", where), had_size = json_int(j, "image_size", where);
    const int had_voxels = j.contains("voxel_dim") ? json_int(j, "voxel_dim", where) : 0;
    if (had_views != views_ || had_size != render_.size || had_voxels != voxel_dim_)
      throw Error(dir_.string() + ": holds objects made with " + std::to_string(had_views) + " views of " + std::to_string(had_size) +
                  " px and " + std::to_string(had_voxels) + "^3 voxels, not " + std::to_string(views_) + " views of " + std::to_string(render_.size) +
                  " px and " + std::to_string(voxel_dim_) + "^3 voxels; make it elsewhere (--out)");
  } else {
    write_index({}, 0);  // records the settings before the first object, for a rerun to check
  }
}

fs::path StoreWriter::object_dir(const StoreObject& o) const {
  if (!is_plain_name(o.category) || !is_plain_name(o.id)) throw Error("object " + quote(o.category + "/" + o.id) + ": not plain names");
  return dir_ / o.category / o.id;
}

bool StoreWriter::complete(const StoreObject& o) const { return fs::is_directory(object_dir(o)); }

double StoreWriter::write(const StoreObject& o, const Mesh& mesh, Renderer& renderer) const {
  const fs::path final_dir = object_dir(o);
  const fs::path tmp = final_dir.parent_path() / (".tmp-" + o.id);
  std::error_code ec;
  fs::remove_all(tmp, ec);  // left by a run that was killed
  fs::create_directories(tmp, ec);
  if (ec) throw Error(tmp.string() + ": cannot create (" + ec.message() + ")");
  try {
    const std::string what = o.category + "/" + o.id;
    auto views = view_set(views_);
    auto t0 = std::chrono::steady_clock::now();
    std::vector<Image> images = renderer.render(mesh, views, what);
    double render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_views(tmp, images, views, render_.camera);
    write_binvox(voxelize(mesh, voxel_dim_), tmp / store::kVoxelFile);
    write_obj(mesh, tmp, store::kModelStem);
    fs::rename(tmp, final_dir, ec);
    if (ec) throw Error(final_dir.string() + ": cannot move the finished object into place (" + ec.message() + ")");
    return render_s;
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

void StoreWriter::write_index(const std::vector<StoreObject>& objects, uint64_t seed) const {
  nlohmann::json list = nlohmann::json::array();
  for (const StoreObject& o : objects) {
    if (!complete(o)) throw Error((dir_ / store::kIndexFile).string() + ": object " + o.category + "/" + o.id + " is not complete");
    list.push_back({{"category", o.category}, {"id", o.id}, {"split", split_name(o.split)}});
  }
  nlohmann::json index = {{"format", store::kFormat}, {"version", store::kVersion}, {"views", views_}, {"image_size", render_.size},
                          {"voxel_dim", voxel_dim_}, {"seed", seed}, {"objects", list}};
  write_file_atomically(dir_ / store::kIndexFile, index.dump(1) + "\n");
}

}  // namespace nvs::data
