#include "voxel_files.hpp"

#include <algorithm>
#include <cctype>
#include <string>

#include "engine/error.hpp"
#include "mat_file.hpp"

namespace nvs::data {

VoxelGrid read_voxels(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".binvox") return read_binvox(path);
  if (ext == ".mat") return read_mat_voxels(path);
  throw Error(path.string() + ": unknown voxel file type '" + ext + "' (.binvox or .mat expected)");
}

}  // namespace nvs::data
