// The procedural shapes: every category's meshes are valid, normalised, closed part by part,
// outward, thick enough for the 32^3 grid, deterministic, and varied within the category.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <glm/geometric.hpp>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "engine/error.hpp"
#include "trainer/data/shape_builder.hpp"
#include "trainer/data/shapes.hpp"

using namespace nvs;
using namespace nvs::data;

namespace {

constexpr int kGrid = 32;

bool is_detail(const Submesh& s) {
  return s.name.size() >= kDetailSuffix.size() && s.name.compare(s.name.size() - kDetailSuffix.size(), kDetailSuffix.size(), kDetailSuffix) == 0;
}

// Vertex ids with equal positions merged: flat-shaded faces have their own vertices, and a
// closed part is closed on positions.
std::vector<uint32_t> welded_ids(const Mesh& mesh) {
  std::map<std::array<uint32_t, 3>, uint32_t> ids;
  std::vector<uint32_t> out(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    std::array<uint32_t, 3> key;
    std::memcpy(key.data(), &mesh.vertices[i].position, sizeof key);
    out[i] = ids.emplace(key, uint32_t(ids.size())).first->second;
  }
  return out;
}

struct Part {
  std::vector<uint32_t> triangles;  // first index of each triangle in Mesh::indices
  const Submesh* submesh;
};

// The connected pieces (over welded positions) of each submesh: the parts the object is made of.
std::vector<Part> parts_of(const Mesh& mesh, const std::vector<uint32_t>& id) {
  std::vector<uint32_t> parent(mesh.vertices.size());
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<Part> parts;
  for (const Submesh& s : mesh.submeshes) {
    std::iota(parent.begin(), parent.end(), 0u);  // each submesh on its own
    for (uint32_t t = s.first_index; t < s.first_index + s.index_count; t += 3)
      for (int k = 1; k < 3; ++k) parent[find(id[mesh.indices[t + k]])] = find(id[mesh.indices[t]]);
    std::map<uint32_t, size_t> part_of_root;
    for (uint32_t t = s.first_index; t < s.first_index + s.index_count; t += 3) {
      auto [it, fresh] = part_of_root.emplace(find(id[mesh.indices[t]]), parts.size());
      if (fresh) parts.push_back({{}, &s});
      parts[it->second].triangles.push_back(t);
    }
  }
  return parts;
}

// Every directed edge (on welded positions) of the submesh's triangles has its reverse as
// often as itself: a closed, consistently oriented surface (a union of such is one too).
size_t unmatched_edges(const Mesh& mesh, const std::vector<uint32_t>& id, const Submesh& s) {
  std::map<std::pair<uint32_t, uint32_t>, int> count;
  size_t degenerate = 0;
  for (uint32_t t = s.first_index; t < s.first_index + s.index_count; t += 3)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = id[mesh.indices[t + k]], b = id[mesh.indices[t + (k + 1) % 3]];
      if (a == b) ++degenerate;
      ++count[{a, b}];
    }
  size_t bad = degenerate;
  for (auto& [edge, n] : count) {
    auto rev = count.find({edge.second, edge.first});
    if (rev == count.end() || rev->second != n) ++bad;
  }
  return bad;
}

glm::dvec3 corner(const Mesh& m, uint32_t t, int k) { return glm::dvec3(m.vertices[m.indices[t + k]].position); }

double signed_volume(const Mesh& mesh, const std::vector<uint32_t>& triangles) {
  double v = 0;
  for (uint32_t t : triangles) v += glm::dot(corner(mesh, t, 0), glm::cross(corner(mesh, t, 1), corner(mesh, t, 2)));
  return v / 6;
}

// Solid occupancy on the 32^3 grid over [-0.5, 0.5]^3, a cell counted when its centre is inside:
// signed crossings of the triangles along a ray in +x through each row of centres (rows nudged
// by a hair so that no ray runs exactly through an edge).
std::vector<uint8_t> occupancy(const Mesh& mesh, const std::vector<uint32_t>& triangles) {
  std::vector<std::vector<std::pair<double, int>>> rows(size_t(kGrid) * kGrid);
  auto centre = [](int i) { return -0.5 + (i + 0.5) / kGrid; };
  const double dy = 1.3e-7, dz = 0.7e-7;
  for (uint32_t t : triangles) {
    glm::dvec3 a = corner(mesh, t, 0), b = corner(mesh, t, 1), c = corner(mesh, t, 2);
    glm::dvec3 n = glm::cross(b - a, c - a);
    if (n.x == 0) continue;
    double y0 = std::min({a.y, b.y, c.y}), y1 = std::max({a.y, b.y, c.y}), z0 = std::min({a.z, b.z, c.z}), z1 = std::max({a.z, b.z, c.z});
    int j0 = std::max(0, int(std::ceil((y0 + 0.5) * kGrid - 0.5 - 1e-6))), j1 = std::min(kGrid - 1, int(std::floor((y1 + 0.5) * kGrid - 0.5 + 1e-6)));
    int k0 = std::max(0, int(std::ceil((z0 + 0.5) * kGrid - 0.5 - 1e-6))), k1 = std::min(kGrid - 1, int(std::floor((z1 + 0.5) * kGrid - 0.5 + 1e-6)));
    for (int j = j0; j <= j1; ++j)
      for (int k = k0; k <= k1; ++k) {
        double y = centre(j) + dy, z = centre(k) + dz;
        auto edge = [&](glm::dvec3 p, glm::dvec3 q) { return (q.y - p.y) * (z - p.z) - (q.z - p.z) * (y - p.y); };
        double e0 = edge(a, b), e1 = edge(b, c), e2 = edge(c, a);
        if (!((e0 > 0 && e1 > 0 && e2 > 0) || (e0 < 0 && e1 < 0 && e2 < 0))) continue;
        double x = a.x - (n.y * (y - a.y) + n.z * (z - a.z)) / n.x;  // on the triangle's plane
        rows[size_t(j) * kGrid + k].push_back({x, n.x < 0 ? 1 : -1});  // entering where the normal faces the ray
      }
  }
  std::vector<uint8_t> cells(size_t(kGrid) * kGrid * kGrid, 0);
  for (int j = 0; j < kGrid; ++j)
    for (int k = 0; k < kGrid; ++k) {
      auto& row = rows[size_t(j) * kGrid + k];
      std::sort(row.begin(), row.end());
      size_t next = 0;
      int winding = 0;
      for (int i = 0; i < kGrid; ++i) {
        while (next < row.size() && row[next].first < centre(i)) winding += row[next++].second;
        cells[(size_t(i) * kGrid + j) * kGrid + k] = winding > 0;
      }
    }
  return cells;
}

std::vector<uint32_t> all_triangles(const Mesh& mesh) {
  std::vector<uint32_t> t;
  for (uint32_t i = 0; i < mesh.indices.size(); i += 3) t.push_back(i);
  return t;
}

double iou(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  size_t both = 0, either = 0;
  for (size_t i = 0; i < a.size(); ++i) both += a[i] && b[i], either += a[i] || b[i];
  return either ? double(both) / double(either) : 1.0;
}

}  // namespace

TEST_CASE("the categories are the paper's 13, in its order", "[data][shapes]") {
  std::vector<std::string> names(categories().begin(), categories().end());
  CHECK(names == std::vector<std::string>{"airplane", "bench", "cabinet", "car", "chair", "display", "lamp", "speaker", "rifle", "sofa", "table", "telephone", "watercraft"});
  CHECK(is_category("lamp"));
  CHECK_FALSE(is_category("Lamp"));
  CHECK_FALSE(is_category(""));
  CHECK_THROWS_WITH(make_shape("spaceship", 0, 0),
                    "unknown category 'spaceship' (known: airplane, bench, cabinet, car, chair, display, lamp, speaker, rifle, sofa, table, telephone, watercraft)");
  CHECK_THROWS_AS(make_shape("", 0, 0), Error);
}

TEST_CASE("every shape is a valid, normalised union of closed, outward, thick parts", "[data][shapes]") {
  const int kIndices = 12;
  for (std::string_view category : categories()) {
    for (uint64_t index = 0; index < kIndices; ++index) {
      std::string what = std::string(category) + " #" + std::to_string(index);
      INFO(what);
      Mesh mesh = make_shape(category, index, 7);
      REQUIRE_NOTHROW(validate(mesh, what));
      CHECK(mesh.triangles() < 6000);

      Box b = bounds(mesh);
      glm::vec3 e = b.hi - b.lo;
      CHECK(std::max({e.x, e.y, e.z}) == Approx(1.0f).margin(1e-4));
      CHECK(b.lo.x >= -0.5001f);
      CHECK(b.lo.y >= -0.5001f);
      CHECK(b.lo.z >= -0.5001f);
      CHECK(b.hi.x <= 0.5001f);
      CHECK(b.hi.y <= 0.5001f);
      CHECK(b.hi.z <= 0.5001f);

      std::set<std::string> names;
      for (const Submesh& s : mesh.submeshes) {
        INFO(s.name);
        CHECK(names.insert(s.name).second);
        CHECK(s.index_count > 0);
        CHECK(s.texture < int(mesh.textures.size()));
        for (int c = 0; c < 3; ++c) CHECK((s.color[c] >= 0 && s.color[c] <= 1));
      }
      for (const Image& t : mesh.textures) {
        CHECK(t.width == 64);
        CHECK(t.height == 64);
        CHECK(t.rgba.size() == size_t(64 * 64 * 4));
      }
      size_t bad_normals = 0, bad_uvs = 0;
      for (const Vertex& v : mesh.vertices) {
        if (std::fabs(glm::length(v.normal) - 1) > 1e-3f) ++bad_normals;
        if (!(v.uv.x >= -1e-5f && v.uv.x <= 1 + 1e-5f && v.uv.y >= -1e-5f && v.uv.y <= 1 + 1e-5f)) ++bad_uvs;
      }
      CHECK(bad_normals == 0);
      CHECK(bad_uvs == 0);
      // Shading: at each triangle's centre the interpolated normal faces the same way as the face.
      size_t inward = 0;
      for (uint32_t t = 0; t < mesh.indices.size(); t += 3) {
        glm::dvec3 face = glm::cross(corner(mesh, t, 1) - corner(mesh, t, 0), corner(mesh, t, 2) - corner(mesh, t, 0));
        glm::dvec3 n(0.0);
        for (int k = 0; k < 3; ++k) n += glm::dvec3(mesh.vertices[mesh.indices[t + k]].normal);
        if (glm::dot(face, n) <= 0) ++inward;
      }
      CHECK(inward == 0);

      std::vector<uint32_t> id = welded_ids(mesh);
      for (const Submesh& s : mesh.submeshes) {
        INFO(s.name);
        CHECK(unmatched_edges(mesh, id, s) == 0);
      }
      for (const Part& p : parts_of(mesh, id)) {
        INFO(p.submesh->name << ", a part of " << p.triangles.size() << " triangles");
        CHECK(signed_volume(mesh, p.triangles) > 0);
        if (is_detail(*p.submesh)) continue;
        // Thick enough for the 32^3 grid: 0.05 across in every direction, and some cell centre inside.
        glm::vec3 lo(1e9f), hi(-1e9f);
        for (uint32_t t : p.triangles)
          for (int k = 0; k < 3; ++k) lo = glm::min(lo, mesh.vertices[mesh.indices[t + k]].position), hi = glm::max(hi, mesh.vertices[mesh.indices[t + k]].position);
        glm::vec3 size = hi - lo;
        CHECK(std::min({size.x, size.y, size.z}) >= 0.05f);
        std::vector<uint8_t> cells = occupancy(mesh, p.triangles);
        CHECK(std::count(cells.begin(), cells.end(), 1) > 0);
      }
    }
  }
}

TEST_CASE("shapes are deterministic in (category, index, seed)", "[data][shapes]") {
  auto same = [](const Mesh& a, const Mesh& b) {
    if (a.vertices.size() != b.vertices.size() || a.indices != b.indices || a.submeshes.size() != b.submeshes.size()) return false;
    if (std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vertex)) != 0) return false;
    for (size_t i = 0; i < a.submeshes.size(); ++i)
      if (a.submeshes[i].color != b.submeshes[i].color || a.submeshes[i].texture != b.submeshes[i].texture || a.submeshes[i].name != b.submeshes[i].name) return false;
    if (a.textures.size() != b.textures.size()) return false;
    for (size_t i = 0; i < a.textures.size(); ++i)
      if (a.textures[i].rgba != b.textures[i].rgba) return false;
    return true;
  };
  for (std::string_view category : categories()) {
    INFO(category);
    Mesh a = make_shape(category, 3, 11);
    CHECK(same(a, make_shape(category, 3, 11)));
    CHECK_FALSE(same(a, make_shape(category, 4, 11)));
    CHECK_FALSE(same(a, make_shape(category, 3, 12)));
  }
}

TEST_CASE("instances of a category differ in proportions, parts and occupancy", "[data][shapes]") {
  const int kInstances = 20;
  std::printf("%-11s %9s %9s %14s %10s %9s\n", "category", "mean tris", "max tris", "extent spread", "part sets", "mean IoU");
  for (std::string_view category : categories()) {
    INFO(category);
    std::vector<glm::vec3> extents;
    std::set<std::array<size_t, 3>> part_sets;  // (materials, parts, triangles): optional parts, part counts
    std::vector<std::vector<uint8_t>> grids;
    size_t tris = 0, max_tris = 0;
    for (int i = 0; i < kInstances; ++i) {
      Mesh m = make_shape(category, uint64_t(i), 1);
      Box b = bounds(m);
      extents.push_back(b.hi - b.lo);
      part_sets.insert({m.submeshes.size(), parts_of(m, welded_ids(m)).size(), m.triangles()});
      grids.push_back(occupancy(m, all_triangles(m)));
      tris += m.triangles();
      max_tris = std::max(max_tris, m.triangles());
    }
    // The largest range, over the three axes, of the normalised extent: how much the
    // proportions vary (0 if every instance had the same bounding box).
    float spread = 0;
    for (int axis = 0; axis < 3; ++axis) {
      float lo = 1, hi = 0;
      for (glm::vec3 e : extents) lo = std::min(lo, e[axis]), hi = std::max(hi, e[axis]);
      spread = std::max(spread, hi - lo);
    }
    double iou_sum = 0;
    int pairs = 0;
    for (int i = 0; i < kInstances; ++i)
      for (int j = i + 1; j < kInstances; ++j) iou_sum += iou(grids[size_t(i)], grids[size_t(j)]), ++pairs;
    double mean_iou = iou_sum / pairs;
    std::printf("%-11s %9zu %9zu %14.2f %10zu %9.2f\n", std::string(category).c_str(), tris / kInstances, max_tris, spread, part_sets.size(), mean_iou);
    CHECK(spread >= 0.25f);
    CHECK(part_sets.size() >= 10);
    CHECK(mean_iou < 0.6);
    for (const auto& g : grids) CHECK(std::count(g.begin(), g.end(), 1) > 0);
  }
}
