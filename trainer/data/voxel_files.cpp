#include "voxel_files.hpp"

#include <string>

#include "engine/error.hpp"
#include "file_io.hpp"
#include "mat_file.hpp"

namespace nvs::data {

VoxelGrid read_voxels(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".binvox") return read_binvox(path);
  if (ext == ".mat") return read_mat_voxels(path);
  throw Error(path.string() + ": unknown voxel file type '" + ext + "' (.binvox or .mat expected)");
}

}  // namespace nvs::data
