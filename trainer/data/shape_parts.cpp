#include "shape_parts.hpp"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <numbers>

#include "engine/error.hpp"

namespace nvs::data::parts {

namespace {

constexpr float kTau = 2.0f * std::numbers::pi_v<float>;

float cross2(glm::vec2 a, glm::vec2 b) { return a.x * b.y - a.y * b.x; }

float signed_area(const std::vector<glm::vec2>& p) {
  float a = 0;
  for (size_t i = 0; i < p.size(); ++i) a += cross2(p[i], p[(i + 1) % p.size()]);
  return 0.5f * a;
}

bool in_triangle(glm::vec2 q, glm::vec2 a, glm::vec2 b, glm::vec2 c) {
  return cross2(b - a, q - a) >= 0 && cross2(c - b, q - b) >= 0 && cross2(a - c, q - c) >= 0;
}

// Ear clipping of a counter-clockwise simple polygon: O(n^3) worst case, and outlines here have
// a few dozen points at most.
std::vector<uint32_t> triangulate(const std::vector<glm::vec2>& p) {
  std::vector<uint32_t> idx(p.size()), tris;
  for (size_t i = 0; i < p.size(); ++i) idx[i] = uint32_t(i);
  glm::vec2 lo = p[0], hi = p[0];
  for (glm::vec2 q : p) lo = glm::min(lo, q), hi = glm::max(hi, q);
  const float well_convex = 1e-9f * glm::dot(hi - lo, hi - lo);
  while (idx.size() > 3) {
    size_t m = idx.size();
    bool clipped = false;
    // Prefer ears whose corner is clearly convex; take any convex one before giving up.
    for (size_t k = 0; k < 2 * m && !clipped; ++k) {
      uint32_t i0 = idx[(k + m - 1) % m], i1 = idx[k % m], i2 = idx[(k + 1) % m];
      if (cross2(p[i1] - p[i0], p[i2] - p[i1]) <= (k < m ? well_convex : 0.0f)) continue;  // reflex or flat corner
      bool empty = true;
      for (uint32_t j : idx)
        if (j != i0 && j != i1 && j != i2 && in_triangle(p[j], p[i0], p[i1], p[i2])) empty = false;
      if (!empty) continue;
      tris.insert(tris.end(), {i0, i1, i2});
      idx.erase(idx.begin() + ptrdiff_t(k % m));
      clipped = true;
    }
    if (!clipped) throw Error("shape part: prism outline is not a simple polygon");
  }
  tris.insert(tris.end(), {idx[0], idx[1], idx[2]});
  return tris;
}

uint32_t add_vertex(Mesh& m, glm::vec3 p, glm::vec3 n, glm::vec2 uv) {
  m.vertices.push_back({p, n, uv});
  return uint32_t(m.vertices.size() - 1);
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (size_t t = 0; t < m.indices.size(); t += 3) {
    glm::dvec3 a = m.vertices[m.indices[t]].position, b = m.vertices[m.indices[t + 1]].position,
               c = m.vertices[m.indices[t + 2]].position;
    v += glm::dot(a, glm::cross(b, c));
  }
  return v / 6;
}

// Two unit vectors perpendicular to `axis` and to each other.
void perpendiculars(glm::vec3 axis, glm::vec3& u, glm::vec3& v) {
  glm::vec3 helper = std::fabs(axis.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
  u = glm::normalize(glm::cross(helper, axis));
  v = glm::cross(axis, u);
}

}  // namespace

Mesh prism(const std::vector<glm::vec2>& outline_in, float z0, float z1) {
  if (outline_in.size() < 3) throw Error("shape part: a prism outline needs 3 points or more");
  std::vector<glm::vec2> outline = outline_in;
  if (signed_area(outline) < 0) std::reverse(outline.begin(), outline.end());
  if (z0 > z1) std::swap(z0, z1);
  size_t n = outline.size();
  std::vector<glm::vec3> bottom(n), top(n);
  glm::vec2 lo = outline[0], hi = outline[0];
  float perimeter = 0;
  for (size_t i = 0; i < n; ++i) {
    bottom[i] = glm::vec3(outline[i], z0);
    top[i] = glm::vec3(outline[i], z1);
    lo = glm::min(lo, outline[i]);
    hi = glm::max(hi, outline[i]);
    perimeter += glm::length(outline[(i + 1) % n] - outline[i]);
  }
  float depth = z1 - z0, cap_scale = 1.0f / std::max({hi.x - lo.x, hi.y - lo.y, depth});
  float side_scale = 1.0f / std::max(perimeter, depth);

  Mesh m;
  std::vector<uint32_t> tris = triangulate(outline);
  uint32_t front = uint32_t(m.vertices.size());
  for (size_t i = 0; i < n; ++i) add_vertex(m, top[i], {0, 0, 1}, (outline[i] - lo) * cap_scale);
  uint32_t back = uint32_t(m.vertices.size());
  for (size_t i = 0; i < n; ++i) add_vertex(m, bottom[i], {0, 0, -1}, (outline[i] - lo) * cap_scale);
  for (size_t t = 0; t < tris.size(); t += 3) {
    m.indices.insert(m.indices.end(), {front + tris[t], front + tris[t + 1], front + tris[t + 2]});
    m.indices.insert(m.indices.end(), {back + tris[t], back + tris[t + 2], back + tris[t + 1]});
  }
  float along = 0;
  for (size_t i = 0; i < n; ++i) {
    size_t j = (i + 1) % n;
    glm::vec2 d = outline[j] - outline[i];
    float len = glm::length(d);
    glm::vec3 normal = glm::normalize(glm::vec3(d.y, -d.x, 0));
    float u0 = along * side_scale, u1 = (along + len) * side_scale, v1 = depth * side_scale;
    uint32_t a = add_vertex(m, bottom[i], normal, {u0, 0});
    uint32_t b = add_vertex(m, bottom[j], normal, {u1, 0});
    uint32_t c = add_vertex(m, top[j], normal, {u1, v1});
    uint32_t e = add_vertex(m, top[i], normal, {u0, v1});
    m.indices.insert(m.indices.end(), {a, b, c, a, c, e});
    along += len;
  }
  return m;
}

Mesh box(glm::vec3 lo, glm::vec3 hi) {
  return prism({{lo.x, lo.y}, {hi.x, lo.y}, {hi.x, hi.y}, {lo.x, hi.y}}, lo.z, hi.z);
}

Mesh slab(const std::vector<glm::vec2>& outline_xz, float y0, float y1) {
  // (x, y, z) -> (x, z, y): the prism's extrusion axis becomes y (a mirror; transform keeps the
  // triangles outward).
  glm::mat4 swap_yz(glm::vec4(1, 0, 0, 0), glm::vec4(0, 0, 1, 0), glm::vec4(0, 1, 0, 0), glm::vec4(0, 0, 0, 1));
  return transformed(prism(outline_xz, y0, y1), swap_yz);
}

Mesh side_prism(const std::vector<glm::vec2>& outline_zy, float x0, float x1) {
  glm::mat4 swap_xz(glm::vec4(0, 0, 1, 0), glm::vec4(0, 1, 0, 0), glm::vec4(1, 0, 0, 0), glm::vec4(0, 0, 0, 1));
  return transformed(prism(outline_zy, x0, x1), swap_xz);
}

Mesh beam(glm::vec3 a, glm::vec3 b, float width, float height) {
  glm::vec3 dir = b - a;
  float len = glm::length(dir);
  dir /= len;
  glm::vec3 side = std::fabs(dir.y) > 0.999f ? glm::vec3(1, 0, 0) : glm::normalize(glm::cross(glm::vec3(0, 1, 0), dir));
  glm::vec3 up = glm::cross(side, dir);
  glm::mat4 frame(glm::vec4(side, 0), glm::vec4(dir, 0), glm::vec4(up, 0), glm::vec4(a, 1));
  return transformed(box({-width / 2, 0, -height / 2}, {width / 2, len, height / 2}), frame);
}

Mesh loft(const std::vector<std::vector<glm::vec3>>& rings, bool smooth) {
  if (rings.size() < 2) throw Error("shape part: a loft needs 2 rings or more");
  bool apex_start = rings.front().size() == 1, apex_end = rings.back().size() == 1;
  size_t first = apex_start ? 1 : 0, last = rings.size() - (apex_end ? 2 : 1);
  if (first > last) throw Error("shape part: a loft needs a ring between its apexes");
  size_t n = rings[first].size();
  for (size_t r = first; r <= last; ++r)
    if (rings[r].size() != n || n < 3) throw Error("shape part: loft rings must have the same size, 3 or more");

  Mesh m;
  // Vertices that share a normal: the sweep's grid by (ring, point), each cap, each apex corner.
  std::vector<size_t> group;
  size_t groups = (last - first + 1) * n;
  auto grid = [&](size_t r, size_t j) { return uint32_t((r - first) * (n + 1) + j); };
  for (size_t r = first; r <= last; ++r)
    for (size_t j = 0; j <= n; ++j) {
      float v = float(r) / float(rings.size() - 1);
      add_vertex(m, rings[r][j % n], {}, {float(j) / float(n), v});
      group.push_back((r - first) * n + j % n);
    }
  auto cap_or_apex = [&](size_t r, bool at_start) {
    if (rings[r].size() == 1) {  // fan to the apex, one apex vertex per triangle
      size_t ring = at_start ? first : last;
      for (size_t j = 0; j < n; ++j) {
        uint32_t apex = add_vertex(m, rings[r][0], {}, {(float(j) + 0.5f) / float(n), at_start ? 0.0f : 1.0f});
        group.push_back(groups++);
        if (at_start) m.indices.insert(m.indices.end(), {apex, grid(ring, j + 1), grid(ring, j)});
        else m.indices.insert(m.indices.end(), {apex, grid(ring, j), grid(ring, j + 1)});
      }
      return;
    }
    glm::vec3 centroid(0.0f);
    for (glm::vec3 p : rings[r]) centroid += p;
    centroid /= float(n);
    uint32_t centre = add_vertex(m, centroid, {}, {0.5f, 0.5f});
    group.push_back(groups);
    uint32_t base = uint32_t(m.vertices.size());
    for (size_t j = 0; j < n; ++j) {
      float a = kTau * float(j) / float(n);
      add_vertex(m, rings[r][j], {}, {0.5f + 0.5f * std::cos(a), 0.5f + 0.5f * std::sin(a)});
      group.push_back(groups);
    }
    ++groups;
    for (size_t j = 0; j < n; ++j) {
      uint32_t a = base + uint32_t(j), b = base + uint32_t((j + 1) % n);
      if (at_start) m.indices.insert(m.indices.end(), {centre, b, a});
      else m.indices.insert(m.indices.end(), {centre, a, b});
    }
  };
  cap_or_apex(0, true);
  for (size_t r = first; r < last; ++r)
    for (size_t j = 0; j < n; ++j) {
      uint32_t a = grid(r, j), b = grid(r, j + 1), c = grid(r + 1, j + 1), d = grid(r + 1, j);
      m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
    }
  cap_or_apex(rings.size() - 1, false);

  // The rings' winding is the caller's; the sign of the enclosed volume says which side is out.
  if (signed_volume(m) < 0)
    for (size_t t = 0; t < m.indices.size(); t += 3) std::swap(m.indices[t + 1], m.indices[t + 2]);
  if (!smooth) {
    Mesh flat;
    for (size_t t = 0; t < m.indices.size(); t += 3) {
      const Vertex &a = m.vertices[m.indices[t]], &b = m.vertices[m.indices[t + 1]], &c = m.vertices[m.indices[t + 2]];
      glm::vec3 face = glm::normalize(glm::cross(b.position - a.position, c.position - a.position));
      for (const Vertex* v : {&a, &b, &c}) flat.indices.push_back(add_vertex(flat, v->position, face, v->uv));
    }
    return flat;
  }
  // Face normals weighted by the triangle's angle at the vertex: unlike area weights, a large face
  // (a deck, a long side) does not drown the narrow faces beside a crease.
  std::vector<glm::vec3> sum(groups, glm::vec3(0.0f));
  for (size_t t = 0; t < m.indices.size(); t += 3) {
    glm::vec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = m.vertices[m.indices[t + k]].position;
    glm::vec3 face = glm::cross(p[1] - p[0], p[2] - p[0]);
    float len = glm::length(face);
    if (len == 0) continue;
    for (int k = 0; k < 3; ++k) {
      glm::vec3 e1 = glm::normalize(p[(k + 1) % 3] - p[k]), e2 = glm::normalize(p[(k + 2) % 3] - p[k]);
      sum[group[m.indices[t + k]]] += std::acos(std::clamp(glm::dot(e1, e2), -1.0f, 1.0f)) * face / len;
    }
  }
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    float len = glm::length(sum[group[i]]);
    m.vertices[i].normal = len > 0 ? sum[group[i]] / len : glm::vec3(0, 1, 0);
  }
  return m;
}

std::vector<glm::vec3> ellipse_ring(glm::vec3 centre, glm::vec3 axis_u, glm::vec3 axis_v, int segments) {
  std::vector<glm::vec3> ring(static_cast<size_t>(segments));
  for (int j = 0; j < segments; ++j) {
    float a = kTau * float(j) / float(segments);
    ring[size_t(j)] = centre + std::cos(a) * axis_u + std::sin(a) * axis_v;
  }
  return ring;
}

Mesh frustum(glm::vec3 a, glm::vec3 b, float ra, float rb, int segments) {
  glm::vec3 axis = glm::normalize(b - a), u, v;
  perpendiculars(axis, u, v);
  auto ring = [&](glm::vec3 c, float r) {
    return r > 0 ? ellipse_ring(c, r * u, r * v, segments) : std::vector<glm::vec3>{c};
  };
  return loft({ring(a, ra), ring(b, rb)});
}

Mesh lathe(glm::vec3 base, const std::vector<glm::vec2>& profile, int segments) {
  std::vector<std::vector<glm::vec3>> rings;
  for (glm::vec2 p : profile) {
    glm::vec3 c = base + glm::vec3(0, p.y, 0);
    rings.push_back(p.x > 0 ? ellipse_ring(c, {p.x, 0, 0}, {0, 0, p.x}, segments) : std::vector<glm::vec3>{c});
  }
  return loft(rings);
}

Mesh ellipsoid(glm::vec3 centre, glm::vec3 radii, int segments, int rings) {
  std::vector<std::vector<glm::vec3>> loops{{centre - glm::vec3(0, radii.y, 0)}};
  for (int k = 1; k < rings; ++k) {
    float t = std::numbers::pi_v<float> * float(k) / float(rings), s = std::sin(t);
    loops.push_back(ellipse_ring(centre - glm::vec3(0, radii.y * std::cos(t), 0), {radii.x * s, 0, 0}, {0, 0, radii.z * s}, segments));
  }
  loops.push_back({centre + glm::vec3(0, radii.y, 0)});
  return loft(loops);
}

Mesh rod(const std::vector<glm::vec3>& points, float radius, int segments) {
  Mesh m;
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    append(m, cylinder(points[i], points[i + 1], radius, segments));
    if (i > 0) append(m, ellipsoid(points[i], glm::vec3(radius), segments, std::max(4, segments / 2 + segments / 2 % 2)));  // even: a ring on the equator
  }
  return m;
}

void transform(Mesh& part, const glm::mat4& m) {
  glm::mat3 linear(m), normal_matrix = glm::transpose(glm::inverse(linear));
  for (Vertex& v : part.vertices) {
    v.position = glm::vec3(m * glm::vec4(v.position, 1.0f));
    v.normal = glm::normalize(normal_matrix * v.normal);
  }
  if (glm::determinant(linear) < 0)
    for (size_t t = 0; t < part.indices.size(); t += 3) std::swap(part.indices[t + 1], part.indices[t + 2]);
}

Mesh transformed(Mesh part, const glm::mat4& m) {
  transform(part, m);
  return part;
}

std::vector<glm::vec2> rounded_rect(glm::vec2 lo, glm::vec2 hi, float radius, int corner_points) {
  float shorter = std::min(hi.x - lo.x, hi.y - lo.y);
  radius = std::min(radius, 0.45f * shorter);
  // Corners too small to see make a plain rectangle (and would leave ear clipping only slivers).
  if (radius < 0.01f * shorter || corner_points < 2) return {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
  std::vector<glm::vec2> out;
  glm::vec2 centres[4] = {{hi.x - radius, lo.y + radius}, {hi.x - radius, hi.y - radius}, {lo.x + radius, hi.y - radius}, {lo.x + radius, lo.y + radius}};
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < corner_points; ++k) {
      float a = kTau * (float(c) - 1.0f + float(k) / float(corner_points - 1)) / 4.0f;
      out.push_back(centres[c] + radius * glm::vec2(std::cos(a), std::sin(a)));
    }
  return out;
}

}  // namespace nvs::data::parts
