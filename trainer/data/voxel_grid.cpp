// VoxelGrid basics and voxel_mesh: the grid as the closed surface of its occupied cells.
#include <algorithm>

#include "engine/error.hpp"
#include "voxels.hpp"

namespace nvs::data {

VoxelGrid VoxelGrid::empty(int dim) {
  if (dim < 1) throw Error("a voxel grid needs a positive size, not " + std::to_string(dim));
  VoxelGrid g;
  g.dim = dim;
  g.occupied.assign(size_t(dim) * dim * dim, 0);
  return g;
}

VoxelGrid resample(const VoxelGrid& grid, int dim) {
  VoxelGrid out = VoxelGrid::empty(dim);
  out.translate = grid.translate, out.scale = grid.scale;
  if (grid.dim % dim == 0) {
    const int f = grid.dim / dim;
    for (int x = 0; x < grid.dim; ++x)
      for (int y = 0; y < grid.dim; ++y)
        for (int z = 0; z < grid.dim; ++z)
          if (grid.at(x, y, z)) out.occupied[out.index(x / f, y / f, z / f)] = 1;
    return out;
  }
  auto source = [&](int i) { return std::min(grid.dim - 1, int((i + 0.5) * grid.dim / dim)); };
  for (int x = 0; x < dim; ++x)
    for (int y = 0; y < dim; ++y)
      for (int z = 0; z < dim; ++z) out.occupied[out.index(x, y, z)] = grid.at(source(x), source(y), source(z)) ? 1 : 0;
  return out;
}

size_t VoxelGrid::count() const { return size_t(std::count_if(occupied.begin(), occupied.end(), [](uint8_t v) { return v != 0; })); }

Mesh voxel_mesh(const VoxelGrid& grid, glm::vec3 color) {
  if (grid.dim < 1 || grid.occupied.size() != size_t(grid.dim) * grid.dim * grid.dim)
    throw Error("voxel_mesh: a grid of size " + std::to_string(grid.dim) + " with " + std::to_string(grid.occupied.size()) + " cells");
  const int d = grid.dim;
  auto filled = [&](int x, int y, int z) { return x >= 0 && y >= 0 && z >= 0 && x < d && y < d && z < d && grid.at(x, y, z); };
  auto corner = [&](glm::ivec3 c) { return grid.translate + glm::vec3(c) / float(d) * grid.scale; };
  Mesh mesh;
  for (int x = 0; x < d; ++x)
    for (int y = 0; y < d; ++y)
      for (int z = 0; z < d; ++z) {
        if (!grid.at(x, y, z)) continue;
        const glm::ivec3 cell(x, y, z);
        for (int axis = 0; axis < 3; ++axis)
          for (int side : {-1, 1}) {
            glm::ivec3 next = cell;
            next[axis] += side;
            if (filled(next.x, next.y, next.z)) continue;
            // The face's corners counter-clockwise seen from +axis in the right-handed frame
            // (u, v, axis); reversed for the face that looks along -axis.
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            glm::ivec3 base = cell;
            if (side > 0) base[axis] += 1;
            glm::ivec3 quad[4] = {base, base, base, base};
            quad[1][u] += 1;
            quad[2][u] += 1;
            quad[2][v] += 1;
            quad[3][v] += 1;
            if (side < 0) std::swap(quad[1], quad[3]);
            glm::vec3 normal(0.0f);
            normal[axis] = float(side);
            const uint32_t first = uint32_t(mesh.vertices.size());
            for (const glm::ivec3& c : quad) mesh.vertices.push_back(Vertex{corner(c), normal, glm::vec2(0.0f)});
            mesh.indices.insert(mesh.indices.end(), {first, first + 1, first + 2, first, first + 2, first + 3});
          }
      }
  Submesh sub;
  sub.index_count = uint32_t(mesh.indices.size());
  sub.color = color;
  sub.name = "voxels";
  mesh.submeshes.push_back(sub);
  return mesh;
}

}  // namespace nvs::data
