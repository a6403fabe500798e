// Mesh files: OBJ (+MTL, textures) written and read back, hand-written OBJ, OFF and STL files,
// the same cube in every format, and one-line errors for broken files.
#include "trainer/data/mesh_io.hpp"

#include <catch2/catch.hpp>
#include <cstring>
#include <fstream>
#include <random>

#include "data_test_meshes.hpp"
#include "engine/error.hpp"
#include "trainer/data/voxels.hpp"

using namespace nvs;
using namespace nvs::data;
namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(text.data(), std::streamsize(text.size()));
  REQUIRE(f.good());
}

// The message of the nvs::Error that reading `p` throws ("" if it reads fine); any other
// exception fails the test.
std::string read_error(const fs::path& p) {
  try {
    read_mesh(p);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Writes `text` to `p`, reads it, and checks the one-line message names the file and `phrase`.
void check_refused(const fs::path& p, const std::string& text, const std::string& phrase) {
  INFO(p.filename().string() + ": " + phrase);
  write_text(p, text);
  std::string message = read_error(p);
  CHECK_THAT(message, Catch::StartsWith(p.string() + ": ") && Catch::Contains(phrase));
  CHECK(message.find('\n') == std::string::npos);
}

Image test_image(int w, int h, uint8_t seed) {
  Image im = make_image(w, h);
  for (size_t i = 0; i < im.rgba.size(); ++i) im.rgba[i] = uint8_t(seed + 37 * i);
  return im;
}

bool same_image(const Image& a, const Image& b) { return a.width == b.width && a.height == b.height && a.rgba == b.rgba; }

bool near(glm::vec3 a, glm::vec3 b, float eps = 1e-6f) { return glm::all(glm::lessThanEqual(glm::abs(a - b), glm::vec3(eps))); }
bool near(glm::vec2 a, glm::vec2 b, float eps = 1e-6f) { return glm::all(glm::lessThanEqual(glm::abs(a - b), glm::vec2(eps))); }

// Same triangles corner by corner (positions, normals, uvs) and the same submeshes and
// textures; the vertex order may differ.
void check_same_mesh(const Mesh& got, const Mesh& want) {
  REQUIRE(got.indices.size() == want.indices.size());
  size_t differ = 0;
  for (size_t i = 0; i < want.indices.size(); ++i) {
    const Vertex &g = got.vertices[got.indices[i]], &w = want.vertices[want.indices[i]];
    differ += !(near(g.position, w.position) && near(g.normal, w.normal) && near(g.uv, w.uv));
  }
  CHECK(differ == 0);
  REQUIRE(got.submeshes.size() == want.submeshes.size());
  for (size_t s = 0; s < want.submeshes.size(); ++s) {
    const Submesh &g = got.submeshes[s], &w = want.submeshes[s];
    INFO("submesh " << s);
    CHECK(g.first_index == w.first_index);
    CHECK(g.index_count == w.index_count);
    CHECK(g.name == w.name);
    CHECK(near(g.color, w.color));
    CHECK(g.texture == w.texture);
  }
  REQUIRE(got.textures.size() == want.textures.size());
  for (size_t t = 0; t < want.textures.size(); ++t) CHECK(same_image(got.textures[t], want.textures[t]));
}

// The cube [-0.3, 0.3]^3 as the formats spell it.
const float kHalf = 0.3f;

std::string cube_off() {
  return "OFF\n"
         "# a cube: corner bits x = 1, y = 2, z = 4\n"
         "8 6 0\n"
         "-0.3 -0.3 -0.3\n 0.3 -0.3 -0.3\n-0.3  0.3 -0.3\n 0.3  0.3 -0.3\n"
         "-0.3 -0.3  0.3\n 0.3 -0.3  0.3\n-0.3  0.3  0.3\n 0.3  0.3  0.3\n"
         "4 0 4 6 2\n4 1 3 7 5\n4 0 1 5 4\n"
         "4 2 6 7 3\n4 0 2 3 1\n4 4 5 7 6  # the +z face\n";
}

std::string cube_ascii_stl(const Mesh& cube) {
  std::string s = "solid cube\n";
  char line[128];
  for (size_t t = 0; t < cube.indices.size(); t += 3) {
    const glm::vec3 a = cube.vertices[cube.indices[t]].position, b = cube.vertices[cube.indices[t + 1]].position,
                    c = cube.vertices[cube.indices[t + 2]].position;
    glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
    std::snprintf(line, sizeof line, "  facet normal %g %g %g\n    outer loop\n", n.x, n.y, n.z);
    s += line;
    for (glm::vec3 p : {a, b, c}) {
      std::snprintf(line, sizeof line, "      vertex %.9g %.9g %.9g\n", p.x, p.y, p.z);
      s += line;
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid cube\n";
}

// With a header that starts with "solid", as many exporters write it, and zero normals (the
// reader computes them from the winding).
std::string cube_binary_stl(const Mesh& cube) {
  std::string s = "solid cube, but binary";
  s.resize(80, ' ');
  uint32_t n = uint32_t(cube.triangles());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (size_t t = 0; t < cube.indices.size(); t += 3) {
    float f[12] = {};
    for (int c = 0; c < 3; ++c) std::memcpy(&f[3 + 3 * c], &cube.vertices[cube.indices[t + size_t(c)]].position, 12);
    s.append(reinterpret_cast<const char*>(f), sizeof f);
    s.append(2, '\0');
  }
  return s;
}

}  // namespace

TEST_CASE("write_obj and read_obj round-trip submeshes, colours and textures", "[meshio]") {
  test::ScratchDir dir("meshio");
  Mesh m = test::uv_sphere(glm::vec3(0.1f, -0.2f, 0.3f), 0.35f, 12, 6);
  for (Vertex& v : m.vertices) v.uv = glm::vec2(v.position.x + 0.5f, 0.3f * v.position.y + 0.25f);
  const uint32_t half = uint32_t(m.indices.size() / 2 / 3 * 3);
  m.submeshes = {Submesh{0, half, glm::vec3(1.0f), 0, "painted"}, Submesh{half, uint32_t(m.indices.size()) - half, {0.1f, 0.2f, 0.3f}, -1, "plain"}};
  m.textures = {test_image(4, 3, 11)};

  write_obj(m, dir.path / "out", "chair");
  for (const char* f : {"chair.obj", "chair.mtl", "chair_tex0.png"}) CHECK(fs::is_regular_file(dir.path / "out" / f));
  CHECK(std::distance(fs::directory_iterator(dir.path / "out"), fs::directory_iterator()) == 3);  // no temporaries left
  Mesh back = read_obj(dir.path / "out" / "chair.obj");
  check_same_mesh(back, m);
  CHECK(back.vertices.size() == m.vertices.size());

  // Names that cannot be written as they are (none, repeated, with a space) become unique ones.
  Mesh named = m;
  named.submeshes[0].name = "";
  named.submeshes[1].name = "two words";
  write_obj(named, dir.path, "named");
  Mesh renamed = read_obj(dir.path / "named.obj");
  REQUIRE(renamed.submeshes.size() == 2);
  CHECK(renamed.submeshes[0].name == "material_0");
  CHECK(renamed.submeshes[1].name == "material_1");
  named.submeshes[0].name = named.submeshes[1].name = "same";
  write_obj(named, dir.path, "same");
  renamed = read_obj(dir.path / "same.obj");
  CHECK(renamed.submeshes[0].name == "same");
  CHECK(renamed.submeshes[1].name == "material_0");
}

TEST_CASE("read_obj reads a hand-written OBJ: quads, missing normals, materials, relative indices", "[meshio]") {
  test::ScratchDir dir("meshio");
  write_text(dir / "mats/model.mtl",
             "newmtl red\nKd 1 0 0\n\n"
             "newmtl wood\nKd 0.5 0.25 0.125\nmap_Kd wood.png\n");
  const Image wood = test_image(2, 2, 5);
  write_png(wood, dir / "mats/wood.png");  // textures are relative to the MTL file
  write_text(dir / "model.obj",
             "# hand-written\n"
             "mtllib mats/model.mtl\n"
             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
             "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
             "vn 0 0 -2\n"
             "f 1/1 2/2 5/1\n"  // no material and no normals
             "usemtl red\n"
             "f 1/1/1 4/4/1 3/3/1 2/2/1\n"  // a quad facing -z
             "usemtl wood\n"
             "f -5/1/1 -4/2/1 -2/3/1\n"  // relative: vertices 1, 2, 4
             "usemtl red\n"
             "f 2/2/1 3/3/1 5/1/1\n");
  Mesh m = read_obj(dir / "model.obj");

  REQUIRE(m.submeshes.size() == 3);  // in the order the faces first use them
  CHECK(m.submeshes[0].name == "");
  CHECK(m.submeshes[0].color == glm::vec3(0.8f));
  CHECK(m.submeshes[0].texture == -1);
  CHECK(m.submeshes[0].index_count == 3);
  CHECK(m.submeshes[1].name == "red");
  CHECK(m.submeshes[1].color == glm::vec3(1, 0, 0));
  CHECK(m.submeshes[1].index_count == 9);  // the quad's two triangles and the last face
  CHECK(m.submeshes[2].name == "wood");
  CHECK(near(m.submeshes[2].color, {0.5f, 0.25f, 0.125f}));
  REQUIRE(m.submeshes[2].texture == 0);
  REQUIRE(m.textures.size() == 1);
  CHECK(same_image(m.textures[0], wood));
  // One vertex per distinct (position, uv, normal) triple.
  CHECK(m.vertices.size() == 9);

  auto corner = [&](size_t i) { return m.vertices[m.indices[i]]; };
  // The face without normals gets its own, from its triangle.
  CHECK(near(corner(0).normal, {0, -1, 0}));
  CHECK(near(corner(2).position, {0, 0, 1}));
  // The quad as the fan (1 4 3) (1 3 2), with the file's normal made unit length.
  const glm::vec3 quad[6] = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {1, 0, 0}};
  for (size_t i = 0; i < 6; ++i) {
    CHECK(near(corner(3 + i).position, quad[i]));
    CHECK(near(corner(3 + i).normal, {0, 0, -1}));
  }
  CHECK(near(corner(4).uv, {0, 1}));
  CHECK(near(corner(9).position, {1, 0, 0}));  // the last red face, after the quad
  CHECK(near(corner(14).position, {0, 1, 0}));  // wood: relative index -2 is vertex 4
  CHECK(near(corner(14).uv, {1, 1}));
}

TEST_CASE("OBJ, OFF, binary STL and ASCII STL of one cube voxelize alike", "[meshio]") {
  test::ScratchDir dir("meshio");
  const Mesh cube = test::box_mesh(glm::vec3(-kHalf), glm::vec3(kHalf));
  const VoxelGrid want = voxelize(cube, 32);
  CHECK(want.count() == 20 * 20 * 20);  // cell centres -0.297 .. 0.297 lie inside

  write_obj(cube, dir.path, "cube");
  write_text(dir / "cube.off", cube_off());
  write_text(dir / "cube.stl", cube_binary_stl(cube));
  write_text(dir / "cube_ascii.STL", cube_ascii_stl(cube));  // any letter case
  for (const char* name : {"cube.obj", "cube.off", "cube.stl", "cube_ascii.STL"}) {
    INFO(name);
    Mesh m = read_mesh(dir / name);
    CHECK(m.triangles() == 12);
    CHECK(test::signed_volume(m) == Approx(std::pow(2.0 * kHalf, 3.0)));
    CHECK(voxelize(m, 32).occupied == want.occupied);
  }

  // OFF shares its 8 corners; STL welds equal corners of facets with the same normal, so each
  // face keeps 4 corners of its own and renders flat.
  CHECK(read_off(dir / "cube.off").vertices.size() == 8);
  for (const char* name : {"cube.stl", "cube_ascii.STL"}) {
    Mesh m = read_stl(dir / name);
    CHECK(m.vertices.size() == 24);
    size_t flat = 0;
    for (size_t t = 0; t < m.indices.size(); t += 3) {
      const Vertex &a = m.vertices[m.indices[t]], &b = m.vertices[m.indices[t + 1]], &c = m.vertices[m.indices[t + 2]];
      flat += near(a.normal, glm::normalize(glm::cross(b.position - a.position, c.position - a.position))) && a.normal == b.normal && b.normal == c.normal;
    }
    CHECK(flat == 12);
  }

  // NOFF: normals from the file, made unit length; counts on the header line.
  write_text(dir / "tri.off", "NOFF 3 1 0\n0 0 0 0 0 3\n1 0 0 0 0 3\n0 1 0 0 0 3\n3 0 1 2\n");
  Mesh tri = read_off(dir / "tri.off");
  REQUIRE(tri.vertices.size() == 3);
  CHECK(near(tri.vertices[1].normal, {0, 0, 1}));
}

TEST_CASE("broken mesh files give one-line errors naming the file and the problem", "[meshio]") {
  test::ScratchDir dir("meshio");
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

  SECTION("OBJ") {
    check_refused(dir / "cut.obj", v3 + "f 1 2", "line 4: face has 2 corners");
    check_refused(dir / "cut2.obj", v3 + "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/", "line 6: cannot read face corner '3/'");
    check_refused(dir / "range.obj", v3 + "f 1 2 9\n", "line 4: face refers to vertex 9 of 3");
    check_refused(dir / "range2.obj", v3 + "vn 0 0 1\nf 1//1 2//1 3//2\n", "line 5: face refers to normal 2 of 1");
    check_refused(dir / "zero.obj", v3 + "f 0 1 2\n", "face refers to vertex 0");
    // A lone carriage return ends a line for tinyobjloader: the face after it is checked too.
    check_refused(dir / "cr.obj", v3 + "g x\rf 1 2 99999999\n", "line 5: face refers to vertex 99999999 of 3");
    check_refused(dir / "cr2.obj", v3 + "g x\rf 1 2 -500\n", "line 5: face refers to vertex -500");
    check_refused(dir / "number.obj", "v 0 0 x\n", "line 1: cannot read 'x' as a number");
    check_refused(dir / "short.obj", "v 0 0 0\nv 1 0", "line 2: vertex has 2 numbers, needs 3");
    check_refused(dir / "empty.obj", v3, "the mesh has no triangles");
    check_refused(dir / "nomtl.obj", "mtllib nothere.mtl\n" + v3 + "f 1 2 3\n", "material file 'nothere.mtl' not found");

    write_text(dir / "x/model.mtl", "newmtl wood\nKd 1 1 1\nmap_Kd wood.png\n");
    write_text(dir / "x/model.obj", "mtllib model.mtl\nusemtl wood\n" + v3 + "f 1 2 3\n");
    CHECK(read_error(dir / "x/model.obj") == (dir / "x/model.obj").string() + ": texture 'wood.png' (from model.mtl) not found");
    write_text(dir / "x/wood.png", "not a png");
    CHECK_THAT(read_error(dir / "x/model.obj"), Catch::StartsWith((dir / "x/model.obj").string() + ": ") && Catch::Contains("wood.png: not a PNG or JPEG image"));
  }

  SECTION("OFF") {
    std::string off = cube_off();
    // Drop the last three vertex lines: the first face line is read where vertex 5 should be.
    size_t first_face = off.find("4 0 4 6 2");
    std::string cut = off.substr(0, first_face - 3 * 15) + off.substr(first_face);
    check_refused(dir / "few.off", cut, "vertex 5 has 5 numbers, expected 3");
    check_refused(dir / "faces.off", off.substr(0, off.find("4 2 6 7 3")), "the file ends after 3 of 6 faces");
    check_refused(dir / "index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "line 6: face refers to vertex 3 of 3");
    check_refused(dir / "count.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "the face lists 4 vertices but has 3 indices");
    check_refused(dir / "huge.off", "OFF\n2000000000 1 0\n0 0 0\n", "the header claims 2000000000 vertices");
    check_refused(dir / "more.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", "more data than the header's 3 vertices and 1 faces");
    check_refused(dir / "nan.off", "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "line 4: cannot read 'zero' as a number");
    check_refused(dir / "notoff.off", "ply\nformat ascii 1.0\n", "not an OFF file");
    check_refused(dir / "none.off", "OFF\n0 0 0\n", "the mesh has no triangles");
  }

  SECTION("STL") {
    const Mesh cube = test::box_mesh(glm::vec3(-kHalf), glm::vec3(kHalf));
    std::string binary = cube_binary_stl(cube);
    check_refused(dir / "cut.stl", binary.substr(0, binary.size() - 10), "a binary STL of 12 triangles has 684 bytes, this file has 674");
    check_refused(dir / "tiny.stl", "abc", "too short for a binary STL");
    std::string ascii = cube_ascii_stl(cube);
    size_t mid = ascii.find("vertex", ascii.find("facet normal", 300));
    check_refused(dir / "cut_ascii.stl", ascii.substr(0, mid + 10), "the file ends inside a facet");
    check_refused(dir / "no_end.stl", ascii.substr(0, ascii.find("endsolid")), "the file ends inside a solid");
    std::string typo = ascii;
    typo.replace(typo.find("endloop"), 7, "endlop");
    check_refused(dir / "typo.stl", typo, "expected 'vertex' or 'endloop', found 'endlop'");
    check_refused(dir / "empty.stl", "solid nothing\nendsolid nothing\n", "the mesh has no triangles");
  }

  SECTION("other") {
    check_refused(dir / "x.ply", "ply\n", "unsupported mesh format (obj, off, stl)");
    CHECK(read_error(dir / "missing.obj") == (dir / "missing.obj").string() + ": no such file");
  }
}

TEST_CASE("mesh files cut at any byte or with bytes overwritten are read or refused, never crash", "[meshio]") {
  test::ScratchDir dir("meshio");
  const Mesh cube = test::box_mesh(glm::vec3(-kHalf), glm::vec3(kHalf));
  write_obj(cube, dir.path, "cube");
  std::ifstream obj_file(dir / "cube.obj", std::ios::binary);
  const std::string obj((std::istreambuf_iterator<char>(obj_file)), {});
  struct Sample {
    const char* name;
    std::string bytes;
    bool binary;  // every shorter file is refused
  };
  const Sample samples[] = {{"cut.obj", obj, false},
                            {"cut.off", cube_off(), false},
                            {"cut.stl", cube_ascii_stl(cube), false},
                            {"cut_binary.stl", cube_binary_stl(cube), true}};
  std::mt19937 rng(1);
  for (const Sample& s : samples) {
    INFO(s.name);
    const fs::path p = dir / s.name;
    size_t refused = 0, read = 0, refused_corrupt = 0;
    for (size_t n = 0; n < s.bytes.size(); ++n) {
      write_text(p, s.bytes.substr(0, n));
      (read_error(p).empty() ? read : refused)++;
    }
    for (int trial = 0; trial < 200; ++trial) {
      std::string corrupt = s.bytes;
      for (int k = 0; k < 3; ++k) corrupt[rng() % corrupt.size()] = char(rng());
      write_text(p, corrupt);
      refused_corrupt += !read_error(p).empty();
    }
    std::printf("%s: of its %zu shorter versions %zu read and %zu refused; 200 corrupted copies: %zu refused\n", s.name, s.bytes.size(), read, refused,
                refused_corrupt);
    if (s.binary) CHECK(read == 0);
    CHECK(refused > 0);
  }
}
