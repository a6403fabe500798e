#pragma once
// Closed test meshes with known volumes (box, UV sphere, torus), built here so the mesh-file and
// voxelizer tests do not depend on the procedural shapes.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <glm/geometric.hpp>
#include <string>

#include "support.hpp"
#include "trainer/data/mesh.hpp"

namespace nvs::test {

// Sum over the triangles of the signed volumes of the tetrahedra they make with the origin:
// the enclosed volume, positive when the triangles face outward.
inline double signed_volume(const data::Mesh& m) {
  double v = 0;
  for (size_t t = 0; t < m.indices.size(); t += 3) {
    glm::dvec3 a = m.vertices[m.indices[t]].position, b = m.vertices[m.indices[t + 1]].position, c = m.vertices[m.indices[t + 2]].position;
    v += glm::dot(a, glm::cross(b, c)) / 6.0;
  }
  return v;
}

inline void flip_triangles(data::Mesh& m) {
  for (size_t t = 0; t < m.indices.size(); t += 3) std::swap(m.indices[t + 1], m.indices[t + 2]);
}

// Normals from the triangles, one submesh, and outward orientation (the builders below only
// keep the orientation consistent).
inline data::Mesh finish(data::Mesh m) {
  if (signed_volume(m) < 0) flip_triangles(m);
  data::Submesh s;
  s.index_count = uint32_t(m.indices.size());
  m.submeshes = {s};
  data::compute_normals(m);
  return m;
}

inline void add_quad(data::Mesh& m, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
}

// Axis-aligned box: 8 shared corners, 12 triangles.
inline data::Mesh box_mesh(glm::vec3 lo, glm::vec3 hi) {
  data::Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({{i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z}});
  // Corner bits x = 1, y = 2, z = 4; each face counter-clockwise seen from outside.
  add_quad(m, 0, 4, 6, 2);  // -x
  add_quad(m, 1, 3, 7, 5);  // +x
  add_quad(m, 0, 1, 5, 4);  // -y
  add_quad(m, 2, 6, 7, 3);  // +y
  add_quad(m, 0, 2, 3, 1);  // -z
  add_quad(m, 4, 5, 7, 6);  // +z
  return finish(m);
}

// A sphere of `segments` around the y axis and `rings` from pole to pole, with one vertex per
// pole: 2 * segments * (rings - 1) triangles.
inline data::Mesh uv_sphere(glm::vec3 centre, float radius, int segments, int rings) {
  data::Mesh m;
  const double pi = std::acos(-1.0);
  m.vertices.push_back({centre + glm::vec3(0, radius, 0)});
  for (int k = 1; k < rings; ++k)
    for (int j = 0; j < segments; ++j) {
      double theta = pi * k / rings, phi = 2 * pi * j / segments;
      m.vertices.push_back({centre + radius * glm::vec3(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi))});
    }
  const uint32_t bottom = uint32_t(m.vertices.size());
  m.vertices.push_back({centre - glm::vec3(0, radius, 0)});
  auto ring = [&](int k, int j) { return uint32_t(1 + (k - 1) * segments + (j % segments)); };
  for (int j = 0; j < segments; ++j) {
    m.indices.insert(m.indices.end(), {0, ring(1, j), ring(1, j + 1)});
    for (int k = 1; k + 1 < rings; ++k) add_quad(m, ring(k, j), ring(k + 1, j), ring(k + 1, j + 1), ring(k, j + 1));
    m.indices.insert(m.indices.end(), {ring(rings - 1, j), bottom, ring(rings - 1, j + 1)});
  }
  return finish(m);
}

// A torus around the y axis: tube radius `r` at distance `R` from the axis.
inline data::Mesh torus_mesh(float R, float r, int segments, int sides) {
  data::Mesh m;
  const double pi = std::acos(-1.0);
  for (int i = 0; i < segments; ++i)
    for (int j = 0; j < sides; ++j) {
      double theta = 2 * pi * i / segments, phi = 2 * pi * j / sides;
      double rho = R + r * std::cos(phi);
      m.vertices.push_back({glm::vec3(rho * std::cos(theta), r * std::sin(phi), rho * std::sin(theta))});
    }
  auto at = [&](int i, int j) { return uint32_t((i % segments) * sides + (j % sides)); };
  for (int i = 0; i < segments; ++i)
    for (int j = 0; j < sides; ++j) add_quad(m, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  return finish(m);
}

}  // namespace nvs::test
