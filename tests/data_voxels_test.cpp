// The voxelizer on closed meshes with known volumes, binvox files byte for byte, and the mesh of
// a grid's cells.
#include "trainer/data/voxels.hpp"

#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <random>

#include "data_test_meshes.hpp"
#include "engine/error.hpp"

using namespace nvs;
using namespace nvs::data;
namespace fs = std::filesystem;

namespace {

glm::vec3 cell_centre(const VoxelGrid& g, int x, int y, int z) {
  return g.translate + (glm::vec3(x, y, z) + 0.5f) / float(g.dim) * g.scale;
}

// Compares the grid with an analytic solid, cell centre by cell centre: no cell may differ
// unless its centre lies within `band` of the surface (where the polygon approximation and the
// centre's exact position decide). Returns how many differ inside the band.
size_t check_against(const VoxelGrid& g, const std::function<bool(glm::vec3)>& inside, const std::function<float(glm::vec3)>& distance,
                     float band) {
  size_t far_wrong = 0, near_wrong = 0;
  for (int x = 0; x < g.dim; ++x)
    for (int y = 0; y < g.dim; ++y)
      for (int z = 0; z < g.dim; ++z) {
        glm::vec3 c = cell_centre(g, x, y, z);
        if (g.at(x, y, z) == inside(c)) continue;
        (distance(c) < band ? near_wrong : far_wrong)++;
      }
  CHECK(far_wrong == 0);
  return near_wrong;
}

double cell_volume(const VoxelGrid& g) { return std::pow(double(g.scale) / g.dim, 3.0); }

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  REQUIRE(f.good());
}

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

std::string binvox_error(const fs::path& p) {
  try {
    read_binvox(p);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

const std::string kHeader2 = "#binvox 1\ndim 2 2 2\ntranslate -0.5 -0.5 -0.5\nscale 1\ndata\n";

}  // namespace

TEST_CASE("voxelize fills a grid-aligned cube exactly", "[voxels]") {
  // Faces on cell boundaries: cells 8..23 along each axis, and rays through the cube's edges
  // and corners along the diagonals.
  Mesh cube = test::box_mesh(glm::vec3(-0.25f), glm::vec3(0.25f));
  CHECK(test::signed_volume(cube) == Approx(0.125));
  VoxelGrid g = voxelize(cube, 32);
  REQUIRE(g.dim == 32);
  CHECK(g.translate == glm::vec3(-0.5f));
  CHECK(g.scale == 1.0f);
  CHECK(g.count() == 16 * 16 * 16);
  size_t misplaced = 0;
  for (int x = 0; x < 32; ++x)
    for (int y = 0; y < 32; ++y)
      for (int z = 0; z < 32; ++z) {
        bool want = x >= 8 && x < 24 && y >= 8 && y < 24 && z >= 8 && z < 24;
        misplaced += g.at(x, y, z) != want;
      }
  CHECK(misplaced == 0);

  // Off-centre and thin: a slab one cell thick stays one cell thick.
  VoxelGrid slab = voxelize(test::box_mesh({-0.5f, -0.5f, 0.0f}, {0.5f, 0.5f, 1.0f / 32}), 32);
  CHECK(slab.count() == 32 * 32);
  for (int x = 0; x < 32; x += 7) CHECK(slab.at(x, 5, 16));
}

TEST_CASE("voxelize with the surface keeps parts thinner than a cell, and adds only cells at the surface", "[voxels]") {
  // A sheet a third of a cell thick between two planes of cell centres: no centre is inside it.
  Mesh sheet = test::box_mesh({-0.4f, -0.4f, 0.02f}, {0.4f, 0.4f, 0.02f + 1.0f / 96});
  CHECK(voxelize(sheet, 32).count() == 0);  // Fill::Interior, the default
  VoxelGrid g = voxelize(sheet, 32, Fill::InteriorAndSurface);
  CHECK(g.count() >= 26 * 26);
  CHECK(g.count() <= 2 * 27 * 27);
  for (int x = 4; x < 28; x += 5) CHECK(g.at(x, 16, 16));

  // A sphere: the interior plus a shell of cells the surface passes through, none far from it.
  Mesh sphere = test::uv_sphere(glm::vec3(0.0f), 0.37f, 96, 48);
  VoxelGrid inner = voxelize(sphere, 32), outer = voxelize(sphere, 32, Fill::InteriorAndSurface);
  size_t added = 0, far = 0;
  for (int x = 0; x < 32; ++x)
    for (int y = 0; y < 32; ++y)
      for (int z = 0; z < 32; ++z) {
        if (inner.at(x, y, z)) CHECK(outer.at(x, y, z));
        if (!outer.at(x, y, z) || inner.at(x, y, z)) continue;
        ++added;
        glm::vec3 c = (glm::vec3(float(x), float(y), float(z)) + 0.5f) / 32.0f - 0.5f;
        far += std::fabs(glm::length(c) - 0.37f) > std::sqrt(3.0f) / 64.0f + 1e-4f;  // centre within half a cell diagonal
      }
  std::printf("sphere r=0.37 at 32^3: %zu interior cells, %zu surface cells added\n", inner.count(), added);
  CHECK(added > 0);
  CHECK(far == 0);
}

TEST_CASE("voxelize matches the analytic volume of a sphere, a rotated cube and a torus", "[voxels]") {
  const int dim = 32;
  const double pi = std::acos(-1.0);

  SECTION("sphere") {
    const float r = 0.4f;
    VoxelGrid g = voxelize(test::uv_sphere(glm::vec3(0.0f), r, 96, 48), dim);
    double want = 4.0 / 3.0 * pi * r * r * r, got = g.count() * cell_volume(g);
    size_t near = check_against(g, [&](glm::vec3 c) { return glm::length(c) < r; }, [&](glm::vec3 c) { return std::abs(glm::length(c) - r); }, 0.01f);
    std::printf("voxelize sphere r=%.2f at %d^3: %zu cells, volume %.5f vs analytic %.5f (%+.2f%%), %zu cells differ near the surface\n", r, dim,
                g.count(), got, want, 100 * (got / want - 1), near);
    CHECK(std::abs(got / want - 1) < 0.03);
  }

  SECTION("rotated cube") {
    const float h = 0.22f;  // half side
    glm::mat4 rot = glm::rotate(glm::mat4(1.0f), 0.7f, glm::normalize(glm::vec3(1, 2, 3)));
    Mesh cube = test::box_mesh(glm::vec3(-h), glm::vec3(h));
    for (Vertex& v : cube.vertices) v.position = glm::vec3(rot * glm::vec4(v.position, 1.0f));
    VoxelGrid g = voxelize(cube, dim);
    glm::mat3 back = glm::transpose(glm::mat3(rot));
    auto local = [&](glm::vec3 c) { return glm::abs(back * c); };
    double want = std::pow(2.0 * h, 3.0), got = g.count() * cell_volume(g);
    size_t near = check_against(
        g, [&](glm::vec3 c) { glm::vec3 l = local(c); return std::max(l.x, std::max(l.y, l.z)) < h; },
        [&](glm::vec3 c) { glm::vec3 l = local(c); return std::abs(std::max(l.x, std::max(l.y, l.z)) - h); }, 0.002f);
    std::printf("voxelize rotated cube side %.2f at %d^3: %zu cells, volume %.5f vs analytic %.5f (%+.2f%%), %zu cells differ near the surface\n",
                2 * h, dim, g.count(), got, want, 100 * (got / want - 1), near);
    CHECK(std::abs(got / want - 1) < 0.03);
  }

  SECTION("torus") {
    const float R = 0.3f, r = 0.15f;
    VoxelGrid g = voxelize(test::torus_mesh(R, r, 128, 48), dim);
    auto tube = [&](glm::vec3 c) { return std::hypot(std::hypot(c.x, c.z) - R, c.y); };
    double want = 2 * pi * pi * R * r * r, got = g.count() * cell_volume(g);
    size_t near = check_against(g, [&](glm::vec3 c) { return tube(c) < r; }, [&](glm::vec3 c) { return std::abs(tube(c) - r); }, 0.01f);
    std::printf("voxelize torus R=%.2f r=%.2f at %d^3: %zu cells, volume %.5f vs analytic %.5f (%+.2f%%), %zu cells differ near the surface\n", R,
                r, dim, g.count(), got, want, 100 * (got / want - 1), near);
    CHECK(std::abs(got / want - 1) < 0.03);
    CHECK_FALSE(g.at(16, 16, 16));  // the hole in the middle
    CHECK(g.at(16 + 10, 16, 16));   // the tube at x = R
  }
}

TEST_CASE("voxelize gives the union of overlapping closed parts", "[voxels]") {
  // Faces on cell boundaries (multiples of 1/32); the parts overlap in cells 13..18.
  const float a = 13.0f / 32 - 0.5f, b = 19.0f / 32 - 0.5f;
  Mesh m = test::box_mesh(glm::vec3(-0.4f), glm::vec3(b));
  append(m, test::box_mesh(glm::vec3(a), glm::vec3(0.4f)));
  VoxelGrid g = voxelize(m, 32);
  auto in_box = [](glm::vec3 c, float lo, float hi) { return glm::all(glm::greaterThan(c, glm::vec3(lo))) && glm::all(glm::lessThan(c, glm::vec3(hi))); };
  size_t wrong = 0, overlap = 0;
  for (int x = 0; x < 32; ++x)
    for (int y = 0; y < 32; ++y)
      for (int z = 0; z < 32; ++z) {
        glm::vec3 c = cell_centre(g, x, y, z);
        bool first = in_box(c, -0.4f, b), second = in_box(c, a, 0.4f);
        wrong += g.at(x, y, z) != (first || second);
        overlap += first && second && g.at(x, y, z);
      }
  CHECK(wrong == 0);
  CHECK(overlap == 6 * 6 * 6);  // counted twice along every ray, and still inside
}

TEST_CASE("voxelize is robust to a small hole and to inside-out meshes", "[voxels]") {
  const float r = 0.4f;
  Mesh closed = test::uv_sphere(glm::vec3(0.0f), r, 64, 32);
  VoxelGrid want = voxelize(closed, 32);
  const double analytic = 4.0 / 3.0 * std::acos(-1.0) * r * r * r;

  SECTION("holes at the pole and on the equator") {
    Mesh holed = closed;
    // Per column of the sphere: the top fan's triangle, the quads from the top down, the bottom
    // fan's triangle. Holes: 4 fan triangles at the top pole, and 2 x 3 quads at the equator
    // around +x.
    std::vector<uint32_t> keep;
    std::vector<glm::vec3> removed;  // centroids
    const size_t per_column = 3 * (2 + 2 * (32 - 2));
    for (size_t t = 0; t < holed.indices.size(); t += 3) {
      size_t column = t / per_column, in_column = t % per_column;
      bool pole = column < 4 && in_column == 0;
      bool equator = column < 2 && in_column >= 3 + 2 * 3 * 14 && in_column < 3 + 2 * 3 * 17;
      if (pole || equator) {
        glm::vec3 sum(0.0f);
        for (size_t c = t; c < t + 3; ++c) sum += holed.vertices[holed.indices[c]].position;
        removed.push_back(sum / 3.0f);
      } else {
        keep.insert(keep.end(), holed.indices.begin() + long(t), holed.indices.begin() + long(t) + 3);
      }
    }
    REQUIRE(removed.size() == 4 + 2 * 2 * 3);
    holed.indices = keep;
    holed.submeshes[0].index_count = uint32_t(keep.size());
    VoxelGrid g = voxelize(holed, 32);

    // Only cells next to a hole may differ from the closed sphere's grid: their centres within a
    // cell of the surface and of a removed triangle (where the missing surface would have
    // passed between two cell centres).
    size_t differ = 0, astray = 0;
    const float cell = 1.0f / 32;
    for (int x = 0; x < 32; ++x)
      for (int y = 0; y < 32; ++y)
        for (int z = 0; z < 32; ++z) {
          if (g.at(x, y, z) == want.at(x, y, z)) continue;
          ++differ;
          glm::vec3 c = cell_centre(g, x, y, z);
          float to_hole = 1e9f;
          for (glm::vec3 h : removed) to_hole = std::min(to_hole, glm::length(c - h));
          astray += !(std::abs(glm::length(c) - r) < cell && to_hole < 2 * cell);
        }
    double got = g.count() * cell_volume(g);
    std::printf("voxelize sphere with %zu triangles removed: volume %.5f = %.1f%% of analytic %.5f, %zu cells differ from the closed sphere\n",
                removed.size(), got, 100 * got / analytic, analytic, differ);
    CHECK(got > 0.97 * analytic);
    CHECK(astray == 0);
  }

  SECTION("inside out") {
    Mesh inverted = closed;
    test::flip_triangles(inverted);
    CHECK(test::signed_volume(inverted) < 0);
    CHECK(voxelize(inverted, 32).occupied == want.occupied);
  }
}

// (Its speed is nvs-bench's "voxelize", not a timed test.)
TEST_CASE("voxelize refuses a bad grid size and an empty mesh", "[voxels]") {
  Mesh sphere = test::uv_sphere(glm::vec3(0.0f), 0.45f, 12, 6);
  CHECK_THROWS_WITH(voxelize(sphere, 0), Catch::Contains("grid size 0 is out of range"));
  CHECK_THROWS_WITH(voxelize(Mesh{}, 32), Catch::Contains("voxelize: the mesh has no triangles"));
}

TEST_CASE("binvox files round-trip and match the format byte for byte", "[voxels]") {
  test::ScratchDir dir("binvox");

  SECTION("a random grid with its placement") {
    VoxelGrid g = VoxelGrid::empty(20);
    std::mt19937 rng(7);
    for (auto& v : g.occupied) v = rng() % 3 == 0;
    for (int i = 0; i < 600; ++i) g.occupied[1000 + size_t(i)] = 1;  // a run longer than 255
    g.translate = {-0.25f, 0.1f, 3.0f};
    g.scale = 1.7f;
    write_binvox(g, dir / "g.binvox");
    VoxelGrid back = read_binvox(dir / "g.binvox");
    CHECK(back.dim == 20);
    CHECK(back.occupied == g.occupied);
    CHECK(back.translate == g.translate);
    CHECK(back.scale == g.scale);
    CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);  // no temporary left
  }

  SECTION("a hand-written 2^3 file, in x, z, y order") {
    // File order n = x * 4 + z * 2 + y: voxels 0, 6 and 7 set, as runs (1,1) (0,5) (1,2).
    const std::string bytes = kHeader2 + std::string("\x01\x01\x00\x05\x01\x02", 6);
    write_bytes(dir / "hand.binvox", bytes);
    VoxelGrid g = read_binvox(dir / "hand.binvox");
    REQUIRE(g.dim == 2);
    CHECK(g.translate == glm::vec3(-0.5f));
    CHECK(g.scale == 1.0f);
    CHECK(g.count() == 3);
    CHECK(g.at(0, 0, 0));  // n = 0
    CHECK(g.at(1, 0, 1));  // n = 6: x 1, z 1, y 0
    CHECK(g.at(1, 1, 1));  // n = 7
    CHECK_FALSE(g.at(1, 1, 0));  // n = 5 (z and y swapped would set this one)
    CHECK_FALSE(g.at(0, 0, 1));  // n = 2
    write_binvox(g, dir / "again.binvox");
    CHECK(read_bytes(dir / "again.binvox") == bytes);

    // Header lines in another order, with CRLF line ends, read the same.
    write_bytes(dir / "order.binvox", "#binvox 1\r\nscale 1\r\ntranslate -0.5 -0.5 -0.5\r\ndim 2 2 2\r\ndata\r\n" + bytes.substr(kHeader2.size()));
    CHECK(read_binvox(dir / "order.binvox").occupied == g.occupied);
  }

  SECTION("broken files") {
    const fs::path p = dir / "bad.binvox";
    const std::string name = p.string();
    auto fails = [&](const std::string& bytes, const std::string& phrase) {
      INFO(phrase);
      write_bytes(p, bytes);
      std::string message = binvox_error(p);
      CHECK_THAT(message, Catch::StartsWith(name + ": ") && Catch::Contains(phrase));
    };
    fails("#binvix 1\n", "not a binvox file");
    fails("PK\x03\x04 zip", "not a binvox file");
    fails("#binvox 1\ntranslate 0 0 0\nscale 1\ndata\n\x01\x08", "no 'dim' line");
    fails("#binvox 1\ndim 2 2 2\ntranslate 0 0 0\ndata\n\x01\x08", "no 'scale' line");
    fails("#binvox 1\ndim 2 2 2\n", "ends before its 'data' line");
    fails("#binvox 1\ndim 2 2 4\ntranslate 0 0 0\nscale 1\ndata\n", "only cubic grids");
    fails("#binvox 1\ndim 5000 5000 5000\ntranslate 0 0 0\nscale 1\ndata\n", "grid size 5000 is out of range");
    fails("#binvox 1\ndim 2 2 x\ntranslate 0 0 0\nscale 1\ndata\n", "cannot read 'x'");
    fails("#binvox 1\ndim 2 2 2\ncolour 1\ndata\n", "unknown header line 'colour 1'");
    fails(kHeader2 + std::string("\x01\x03\x00", 3), "data ends after 3 of 8 voxels");
    fails("#binvox 1\ndim 32 32 32\ntranslate 0 0 0\nscale 1\ndata\n" + std::string(100, '\x01'), "data ends after 50 of 32768 voxels");
    fails(kHeader2 + std::string("\x01\x00\x00\x08", 4), "run of length 0 at voxel 0");
    fails(kHeader2 + std::string("\x01\x02\x07\x06", 4), "voxel value 7 at voxel 2");
    fails(kHeader2 + std::string("\x01\x05\x00\x05", 4), "cover more than the 8 voxels");
    CHECK_THAT(binvox_error(dir / "none.binvox"), Catch::Contains("none.binvox: no such file"));

    // Every shorter version of a valid file is refused.
    VoxelGrid g = VoxelGrid::empty(6);
    for (size_t i = 0; i < g.occupied.size(); i += 5) g.occupied[i] = 1;
    write_binvox(g, dir / "whole.binvox");
    const std::string whole = read_bytes(dir / "whole.binvox");
    size_t accepted = 0;
    for (size_t n = 0; n < whole.size(); ++n) {
      write_bytes(p, whole.substr(0, n));
      accepted += binvox_error(p).empty();
    }
    CHECK(accepted == 0);
  }
}

TEST_CASE("voxel_mesh gives the outward faces of the occupied cells", "[voxels]") {
  SECTION("two neighbours share no face") {
    VoxelGrid g = VoxelGrid::empty(4);
    g.occupied[g.index(1, 2, 3)] = g.occupied[g.index(2, 2, 3)] = 1;
    g.translate = {1, 2, 3};
    g.scale = 2;
    Mesh m = voxel_mesh(g, glm::vec3(0.2f, 0.4f, 0.6f));
    validate(m, "voxel_mesh");
    CHECK(m.triangles() == 10 * 2);
    REQUIRE(m.submeshes.size() == 1);
    CHECK(m.submeshes[0].color == glm::vec3(0.2f, 0.4f, 0.6f));
    Box b = bounds(m);
    CHECK(b.lo == glm::vec3(1.5f, 3.0f, 4.5f));
    CHECK(b.hi == glm::vec3(2.5f, 3.5f, 5.0f));
    CHECK(test::signed_volume(m) == Approx(2 * std::pow(0.5, 3.0)));
  }

  SECTION("a random blob voxelizes back to itself, with flat outward normals") {
    VoxelGrid g = VoxelGrid::empty(10);
    std::mt19937 rng(3);
    for (int x = 1; x < 9; ++x)
      for (int y = 1; y < 9; ++y)
        for (int z = 1; z < 9; ++z) g.occupied[g.index(x, y, z)] = rng() % 2;
    Mesh m = voxel_mesh(g);
    CHECK(test::signed_volume(m) == Approx(g.count() * cell_volume(g)));
    size_t bad_normals = 0;
    for (size_t t = 0; t < m.indices.size(); t += 3) {
      const Vertex &a = m.vertices[m.indices[t]], &b = m.vertices[m.indices[t + 1]], &c = m.vertices[m.indices[t + 2]];
      glm::vec3 n = glm::normalize(glm::cross(b.position - a.position, c.position - a.position));
      bad_normals += !(glm::length(n - a.normal) < 1e-5f && a.normal == b.normal && b.normal == c.normal);
    }
    CHECK(bad_normals == 0);
    CHECK(voxelize(m, 10).occupied == g.occupied);
  }
}

TEST_CASE("resample: coarser by an integer factor keeps any occupied cell, otherwise the cell under each centre", "[voxels]") {
  VoxelGrid g = VoxelGrid::empty(8);
  g.translate = glm::vec3(-1.0f), g.scale = 2.0f;
  g.occupied[g.index(0, 0, 0)] = 1;  // one fine cell: its coarse cell at 4^3 and 2^3
  g.occupied[g.index(7, 5, 2)] = 1;
  VoxelGrid c = resample(g, 4);
  CHECK(c.dim == 4);
  CHECK(c.translate == g.translate);
  CHECK(c.scale == g.scale);
  CHECK(c.count() == 2);
  CHECK(c.at(0, 0, 0));
  CHECK(c.at(3, 2, 1));
  CHECK(resample(g, 2).count() == 2);
  CHECK(resample(g, 8).occupied == g.occupied);
  // Finer, or a ratio that is not an integer: nearest. 8 -> 16 doubles every cell.
  VoxelGrid f = resample(g, 16);
  CHECK(f.count() == 16);
  CHECK(f.at(1, 1, 1));
  CHECK(f.at(15, 11, 5));
  VoxelGrid n = resample(g, 3);  // centres at 1.33, 4, 6.67 of 8: cells 1, 4, 6
  CHECK(n.count() == 0);
  g.occupied[g.index(6, 4, 1)] = 1;
  CHECK(resample(g, 3).count() == 1);
  CHECK(resample(g, 3).at(2, 1, 0));
}
