#pragma once
// Solid voxel occupancy grids, the voxelizer, and binvox files.
//
// A grid of dim^3 cells covers the cube [translate, translate + scale]^3 in object
// coordinates (y up); cell (x, y, z) has its centre at translate + (i + 0.5) / dim * scale.
// In memory the cells are in x, y, z order (z fastest), as Pix2Vox's binvox_rw
// read_as_3d_array returns them; binvox files store x, z, y (y fastest).
#include <cstdint>
#include <filesystem>
#include <glm/vec3.hpp>
#include <vector>

#include "mesh.hpp"

namespace nvs::data {

struct VoxelGrid {
  int dim = 0;
  std::vector<uint8_t> occupied;  // dim^3 values, 0 or 1, index (x * dim + y) * dim + z
  glm::vec3 translate{-0.5f};
  float scale = 1.0f;

  static VoxelGrid empty(int dim);
  size_t index(int x, int y, int z) const { return (size_t(x) * dim + y) * dim + z; }
  bool at(int x, int y, int z) const { return occupied[index(x, y, z)] != 0; }
  size_t count() const;  // occupied cells
};

// What voxelize marks occupied.
enum class Fill {
  Interior,            // cells whose centre is inside the mesh
  InteriorAndSurface,  // and cells the surface passes through, as binvox (and so ShapeNetVox32)
                       // marks them: a part thinner than a cell (a wing, a lamp's arm) stays
};

// Solid occupancy of a (normalised) mesh on the grid over [-0.5, 0.5]^3. Inside is decided by
// signed ray crossings (the winding number along a ray) voted over several directions, so
// overlapping closed parts, small holes and non-manifold edges do not flip whole rows.
VoxelGrid voxelize(const Mesh& mesh, int dim = 32, Fill fill = Fill::Interior);

// The grid at another resolution over the same cube. Coarser by an integer factor: a cell is
// occupied where any of the finer cells it covers is (thin parts stay, as in binvox's own
// downsampling); otherwise each cell takes the cell of the grid under its centre.
VoxelGrid resample(const VoxelGrid& grid, int dim);

VoxelGrid read_binvox(const std::filesystem::path& path);
// Written to a temporary name and renamed.
void write_binvox(const VoxelGrid& grid, const std::filesystem::path& path);

// The cubes of the occupied cells (only faces between an occupied and an empty cell) as a
// mesh in object coordinates, so a grid renders through the mesh renderer.
Mesh voxel_mesh(const VoxelGrid& grid, glm::vec3 color = glm::vec3(0.7f));

}  // namespace nvs::data
