#include "mesh.hpp"

#include <cmath>
#include <glm/geometric.hpp>
#include <limits>

#include "engine/error.hpp"

namespace nvs::data {

Box bounds(const Mesh& mesh) {
  if (mesh.indices.empty()) throw Error("bounds of an empty mesh");
  Box b{glm::vec3(std::numeric_limits<float>::max()), glm::vec3(-std::numeric_limits<float>::max())};
  for (uint32_t i : mesh.indices) {
    b.lo = glm::min(b.lo, mesh.vertices[i].position);
    b.hi = glm::max(b.hi, mesh.vertices[i].position);
  }
  return b;
}

void normalize_to_unit_cube(Mesh& mesh) {
  Box b = bounds(mesh);
  glm::vec3 centre = 0.5f * (b.lo + b.hi), extent = b.hi - b.lo;
  float longest = std::max(extent.x, std::max(extent.y, extent.z));
  float s = longest > 0 ? 1.0f / longest : 1.0f;
  for (Vertex& v : mesh.vertices) v.position = (v.position - centre) * s;
}

void compute_normals(Mesh& mesh) {
  for (Vertex& v : mesh.vertices) v.normal = glm::vec3(0.0f);
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    Vertex &a = mesh.vertices[mesh.indices[t]], &b = mesh.vertices[mesh.indices[t + 1]], &c = mesh.vertices[mesh.indices[t + 2]];
    glm::vec3 n = glm::cross(b.position - a.position, c.position - a.position);  // length = 2 * area
    a.normal += n;
    b.normal += n;
    c.normal += n;
  }
  for (Vertex& v : mesh.vertices) {
    float l = glm::length(v.normal);
    v.normal = l > 0 ? v.normal / l : glm::vec3(0, 1, 0);
  }
}

void append(Mesh& mesh, const Mesh& part) {
  uint32_t base = uint32_t(mesh.vertices.size()), first = uint32_t(mesh.indices.size());
  int tex_base = int(mesh.textures.size());
  mesh.vertices.insert(mesh.vertices.end(), part.vertices.begin(), part.vertices.end());
  for (uint32_t i : part.indices) mesh.indices.push_back(base + i);
  for (Submesh s : part.submeshes) {
    s.first_index += first;
    if (s.texture >= 0) s.texture += tex_base;
    mesh.submeshes.push_back(s);
  }
  mesh.textures.insert(mesh.textures.end(), part.textures.begin(), part.textures.end());
}

void validate(const Mesh& mesh, const std::string& what) {
  if (mesh.indices.empty()) throw Error(what + ": the mesh has no triangles");
  if (mesh.indices.size() % 3) throw Error(what + ": the index count is not a multiple of 3");
  for (uint32_t i : mesh.indices)
    if (i >= mesh.vertices.size()) throw Error(what + ": a triangle refers to vertex " + std::to_string(i) + " of " + std::to_string(mesh.vertices.size()));
  for (const Vertex& v : mesh.vertices)
    if (!std::isfinite(v.position.x) || !std::isfinite(v.position.y) || !std::isfinite(v.position.z))
      throw Error(what + ": a vertex has a non-finite coordinate");
  uint32_t next = 0;
  for (const Submesh& s : mesh.submeshes) {
    if (s.first_index != next || s.index_count % 3) throw Error(what + ": submeshes do not cover the triangles in order");
    if (s.texture >= int(mesh.textures.size())) throw Error(what + ": a submesh refers to a missing texture");
    next += s.index_count;
  }
  if (next != mesh.indices.size()) throw Error(what + ": submeshes do not cover the triangles in order");
}

}  // namespace nvs::data
