#pragma once
// Ground-truth voxels from any of the datasets' files, chosen by extension: .binvox (our store,
// R2N2's ShapeNetVox32) or .mat (Pix3D's voxel.mat).
#include <filesystem>

#include "voxels.hpp"

namespace nvs::data {

VoxelGrid read_voxels(const std::filesystem::path& path);

}  // namespace nvs::data
