#pragma once
// Triangle meshes as the renderer, the voxelizer and the mesh files see them: indexed vertices
// with a normal and a texture coordinate each, and submeshes that each carry one material (a
// diffuse colour and, optionally, a diffuse texture).
#include <cstdint>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

#include "image.hpp"

namespace nvs::data {

struct Vertex {
  glm::vec3 position{0.0f};
  glm::vec3 normal{0.0f};  // unit length, outward
  glm::vec2 uv{0.0f};      // texture coordinate; (0, 0) is the texture's bottom-left, as in OBJ
};

struct Submesh {
  uint32_t first_index = 0, index_count = 0;  // a range of Mesh::indices, whole triangles
  glm::vec3 color{0.8f};                      // diffuse colour (MTL Kd), linear 0..1
  int texture = -1;                           // index into Mesh::textures, or -1: colour only
  std::string name;                           // material name, kept for OBJ/MTL round trips
};

struct Mesh {
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;  // triangles, counter-clockwise seen from outside
  std::vector<Submesh> submeshes;
  std::vector<Image> textures;

  size_t triangles() const { return indices.size() / 3; }
};

struct Box {
  glm::vec3 lo{0.0f}, hi{0.0f};
};

Box bounds(const Mesh& mesh);  // of the vertices that triangles use; throws on an empty mesh
// Centres the bounding box at the origin and scales its longest side to 1, so the object lies
// in [-0.5, 0.5]^3 as in ShapeNetVox32 / binvox's normalised grid.
void normalize_to_unit_cube(Mesh& mesh);
// Area-weighted vertex normals from the triangles (for files without normals).
void compute_normals(Mesh& mesh);
// Appends `part` (its submeshes and textures re-indexed) to `mesh`.
void append(Mesh& mesh, const Mesh& part);
// Throws nvs::Error naming `what` (a file name or an object) if the mesh has no triangles,
// an index out of range, a non-finite coordinate, or submeshes that do not cover the indices.
void validate(const Mesh& mesh, const std::string& what);

}  // namespace nvs::data
