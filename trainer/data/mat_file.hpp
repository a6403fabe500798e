#pragma once
// Pix3D's voxel.mat: a MATLAB Level 5 MAT file (as MATLAB's save -v6 / -v7 and scipy's
// savemat write it) holding a cubic 3-D numeric or logical array named 'voxel' (128^3 in
// Pix3D), plain or zlib-compressed (miCOMPRESSED), little- or big-endian.
//
// Axes: MATLAB stores voxel(i, j, k) column-major, at i + D * (j + D * k). Pix3D's grids are in
// the model's own frame; we take them as Mesh R-CNN does (read_voxel in meshrcnn/utils/shape.py:
// np.rot90(voxel, k=3, axes=(1, 2)) puts them in the frame of the model's OBJ, y up), so
// voxel(i, j, k) is our cell (x, y, z) = (i, k, D - 1 - j). The grid is taken to span the unit
// cube [-0.5, 0.5]^3 (translate -0.5, scale 1), as our own voxels do; the evaluation resamples
// it to 32^3.
#include <filesystem>

#include "voxels.hpp"

namespace nvs::data {

// A cell is occupied where the value is above 0.5 (1 / true in Pix3D). Throws nvs::Error naming
// the file for anything else: not a Level 5 MAT file (v4, or v7.3 which is HDF5), truncated or
// corrupt data, no 'voxel' variable, or one that is complex, sparse, not 3-D or not cubic.
VoxelGrid read_mat_voxels(const std::filesystem::path& path);

}  // namespace nvs::data
