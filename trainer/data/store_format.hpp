#pragma once
// Our dataset store on disk, as `nvs data make` writes it and Dataset::open_store reads it.
// The writer follows this exactly; the reader rejects anything else with an error naming the
// file.
//
// DIR/index.json, written when a store is started (no objects: it records the settings) and
// again at the end, listing only objects that are complete:
//   {"format": "nvs-dataset", "version": 1, "views": 11 | 24, "image_size": 128, "voxel_dim": 32, "seed": S,
//    "objects": [{"category": "chair", "id": "3f2a9c01d4e5b6a7", "split": "train"}, ...]}
//   - category and id are plain names (not empty, not "." or "..", no '/' or '\\'): each names
//     a directory below DIR, and an index must never make a reader look outside DIR;
//   - split is "train", "val" or "test"; (category, id) is listed once;
//   - image_size is the side of the square view images, in pixels; voxel_dim the side of the
//     voxel grids (written by the writer, which refuses to add to a store of other settings;
//     the reader takes it from the binvox files); seed is the generator's
//     seed (recorded for reproducibility; the reader does not need it). Other keys are ignored.
//
// DIR/<category>/<id>/, one per listed object:
//   model.obj (+ model.mtl, model_texN.png)  the normalised mesh (write_obj(mesh, dir, "model"))
//   model.binvox                             its voxels (write_binvox)
//   00.png .. NN.png                         one image per view, in the order of view_set(views)
//   views.json                               {"views": [{"index": 0, "azimuth": 0.0,
//                                              "elevation": 0.0, "distance": 1.8, "fov": 60.0,
//                                              "image": "00.png"}, ...]}
//   - views.json lists exactly `views` entries, entry i with index i, the azimuth and elevation
//     of view_set(views)[i] (degrees), the camera distance (object units) and vertical field of
//     view (degrees) it was rendered with, and its image: a plain file name in the object's
//     directory (view_image_name(i)).
#include <cstdio>
#include <string>

namespace nvs::data::store {

inline constexpr const char* kIndexFile = "index.json";
inline constexpr const char* kFormat = "nvs-dataset";
inline constexpr int kVersion = 1;
inline constexpr const char* kViewsFile = "views.json";
inline constexpr const char* kModelStem = "model";  // model.obj, model.mtl, model_texN.png
inline constexpr const char* kVoxelFile = "model.binvox";

inline std::string view_image_name(int index) {
  char name[16];
  std::snprintf(name, sizeof name, "%02d.png", index);
  return name;
}

}  // namespace nvs::data::store
