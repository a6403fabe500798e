#pragma once
// Pix3D's photographs as the views of a model's view set, for `nvs eval --pix3d` (the paper's
// real-image experiment): the records of one 3D model (its voxel file) grouped into one object;
// each photograph at the view of the set its camera is nearest to (the first listed where
// several are); cropped to a square around its mask's bounding box, so that the object fills
// the frame as much as it does in our renders, with the mask as alpha, and resized to the
// model's image size; views no photograph maps to left transparent and marked unavailable
// (ObjectEntry::available); the voxels resampled to the model's grid. Written as a store's
// object directories under `dir` (NN.png, model.binvox), so the evaluation reads them as it reads
// our own views.
#include <cstddef>
#include <filesystem>
#include <vector>

#include "dataset.hpp"

namespace nvs::data {

struct Pix3dViews {
  std::vector<ObjectEntry> objects;  // 3D models with at least two available views, split Test
  size_t photographs = 0;            // the records used
  size_t same_view = 0;              // records dropped: their model has a photograph at that view already
  size_t single_view = 0;            // models dropped: all their photographs map to one view
};

// `pix3d` is a Pix3D dataset (Dataset::open of its json). Throws nvs::Error naming the file that
// does not read.
Pix3dViews prepare_pix3d_views(const Dataset& pix3d, int views, int image_size, int voxel_dim, const std::filesystem::path& dir);

// The fraction of a square render's side that a unit-cube object spans: 1 / (2 d tan(fov / 2))
// for the default camera, about 0.48 (views.hpp).
float render_object_fraction();

}  // namespace nvs::data
