// read_obj: tinyobjloader parses the OBJ and its MTL files. It is lenient where we must not be
// (an unparsable number reads as 0, an index past the end is kept, a face with two corners is
// dropped), so the text is checked line by line first. Polygons become triangle fans, faces are
// grouped by material into submeshes, and diffuse textures load relative to their MTL file.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <glm/geometric.hpp>
#include <map>
#include <sstream>
#include <unordered_map>

#include "engine/error.hpp"
#include "file_io.hpp"
#include "mesh_io.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

namespace {

// What tinyobjloader would accept silently, refused with the line it is on.
class ObjChecker {
 public:
  explicit ObjChecker(const std::string& where) : where_(where) {}

  void check(std::string_view text) {
    TextLines lines(text);
    std::string_view line;
    while (lines.next(line)) {
      line_ = lines.number();
      std::vector<std::string_view> words = split_words(strip_comment(line));
      if (words.empty()) continue;
      if (words[0] == "v") {
        numbers(words, 3, "vertex");
        ++positions_;
      } else if (words[0] == "vt") {
        numbers(words, 1, "texture coordinate");
        ++uvs_;
      } else if (words[0] == "vn") {
        numbers(words, 3, "normal");
        ++normals_;
      } else if (words[0] == "f") {
        face(words);
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(where_ + ": line " + std::to_string(line_) + ": " + what);
  }

  void numbers(const std::vector<std::string_view>& words, size_t needed, const char* what) const {
    if (words.size() - 1 < needed)
      fail(std::string(what) + " has " + std::to_string(words.size() - 1) + " numbers, needs " + std::to_string(needed) + " (file cut off?)");
    for (size_t i = 1; i < words.size(); ++i) {
      float value;
      if (!parse_float(words[i], value)) fail("cannot read " + quote(words[i]) + " as a number");
      if (!std::isfinite(value)) fail(std::string(what) + " coordinate " + quote(words[i]) + " is not finite");
    }
  }

  // "v", "v/vt", "v//vn" or "v/vt/vn": 1-based indices, negative ones counted back from the
  // latest element.
  void face(const std::vector<std::string_view>& words) const {
    size_t corners = words.size() - 1;
    if (corners < 3) fail("face has " + std::to_string(corners) + " corners, needs 3 or more (file cut off?)");
    if (corners > 255) fail("face has " + std::to_string(corners) + " corners, more than the 255 supported");
    for (size_t i = 1; i < words.size(); ++i) {
      std::string_view corner = words[i];
      std::string_view parts[3];
      size_t n = 0;
      for (size_t start = 0;; ++n) {
        size_t slash = corner.find('/', start);
        if (n == 3) fail("cannot read face corner " + quote(corner));
        parts[n] = corner.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
        if (slash == std::string_view::npos) {
          ++n;
          break;
        }
        start = slash + 1;
      }
      index(corner, parts[0], positions_, "vertex");
      if (n >= 2 && !(n == 3 && parts[1].empty())) index(corner, parts[1], uvs_, "texture coordinate");
      if (n == 3) index(corner, parts[2], normals_, "normal");
    }
  }

  void index(std::string_view corner, std::string_view text, int64_t count, const char* what) const {
    int64_t i;
    if (!parse_int(text, i)) fail("cannot read face corner " + quote(corner));
    if (i == 0) fail(std::string("face refers to ") + what + " 0 (OBJ indices start at 1)");
    if (i > count || -i > count)
      fail(std::string("face refers to ") + what + " " + std::to_string(i) + " of " + std::to_string(count));
  }

  const std::string& where_;
  size_t line_ = 0;
  int64_t positions_ = 0, uvs_ = 0, normals_ = 0;
};

// Opens each `mtllib` file relative to the OBJ's directory, and remembers which file each
// material came from (its textures are relative to that file) and the first one missing.
class MtlFiles : public tinyobj::MaterialReader {
 public:
  explicit MtlFiles(fs::path dir) : dir_(std::move(dir)) {}

  bool operator()(const std::string& name, std::vector<tinyobj::material_t>* materials, std::map<std::string, int>* names,
                  std::string* warn, std::string* err) override {
    std::ifstream in(dir_ / name);
    if (!in) {
      if (missing.empty()) missing = name;
      return false;
    }
    sources_.push_back({materials->size(), name});
    tinyobj::LoadMtl(names, materials, &in, warn, err);
    return true;
  }

  // The MTL file (as the OBJ names it) that defined material `m`.
  const std::string& source(size_t m) const {
    size_t s = 0;
    while (s + 1 < sources_.size() && sources_[s + 1].first <= m) ++s;
    return sources_[s].second;
  }
  fs::path directory_of(const std::string& mtl) const { return (dir_ / mtl).parent_path(); }

  std::string missing;

 private:
  fs::path dir_;
  std::vector<std::pair<size_t, std::string>> sources_;  // first material index, file name
};

// A vertex is one distinct (position, texture coordinate, normal) index triple.
struct CornerKey {
  int v, vt, vn;
  bool operator==(const CornerKey&) const = default;
};
struct CornerHash {
  size_t operator()(const CornerKey& k) const {
    return std::hash<uint64_t>()((uint64_t(uint32_t(k.v)) << 32) ^ (uint64_t(uint32_t(k.vt)) << 16) ^ uint64_t(uint32_t(k.vn)));
  }
};

}  // namespace

Mesh read_obj(const fs::path& path) {
  const std::string where = path.string();
  std::string text = read_file_bytes(path);
  ObjChecker(where).check(text);

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  MtlFiles mtl(path.parent_path());
  std::istringstream in(std::move(text));
  // Not triangulated by tinyobjloader: its ear clipping can drop triangles; fans are exact for
  // the convex polygons mesh files hold.
  bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, &mtl, /*triangulate=*/false,
                             /*default_vcols_fallback=*/false);
  if (!mtl.missing.empty()) throw Error(where + ": material file " + quote(mtl.missing) + " not found");
  if (!ok) {
    std::string first = err.substr(0, err.find('\n'));
    throw Error(where + ": " + (first.empty() ? std::string("tinyobjloader could not parse it") : first));
  }

  // Triangle corners per material (-1: none), materials in the order faces first use them.
  std::vector<int> order;
  std::map<int, std::vector<tinyobj::index_t>> corners;
  for (const tinyobj::shape_t& shape : shapes) {
    size_t offset = 0;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      size_t n = shape.mesh.num_face_vertices[f];
      int material = shape.mesh.material_ids[f];
      auto [it, fresh] = corners.try_emplace(material);
      if (fresh) order.push_back(material);
      for (size_t i = 1; i + 1 < n; ++i)
        for (size_t c : {size_t(0), i, i + 1}) it->second.push_back(shape.mesh.indices[offset + c]);
      offset += n;
    }
  }

  Mesh mesh;
  std::unordered_map<CornerKey, uint32_t, CornerHash> vertex_of;
  std::vector<bool> file_normal;
  std::map<fs::path, int> texture_of;
  for (int material : order) {
    Submesh sub;
    sub.first_index = uint32_t(mesh.indices.size());
    for (const tinyobj::index_t& c : corners[material]) {
      // Checked again here, on what tinyobjloader made of the file: the line check above must
      // not be the only thing between a hostile file and these reads.
      if (c.vertex_index < 0 || size_t(c.vertex_index) >= attrib.vertices.size() / 3 || c.texcoord_index < -1 ||
          (c.texcoord_index >= 0 && size_t(c.texcoord_index) >= attrib.texcoords.size() / 2) || c.normal_index < -1 ||
          (c.normal_index >= 0 && size_t(c.normal_index) >= attrib.normals.size() / 3))
        throw Error(path.string() + ": a face refers to a vertex, texture coordinate or normal the file does not have");
      auto [it, fresh] = vertex_of.try_emplace(CornerKey{c.vertex_index, c.texcoord_index, c.normal_index}, uint32_t(mesh.vertices.size()));
      if (fresh) {
        Vertex v;
        const float* p = &attrib.vertices[3 * size_t(c.vertex_index)];
        v.position = {p[0], p[1], p[2]};
        if (c.texcoord_index >= 0) v.uv = {attrib.texcoords[2 * size_t(c.texcoord_index)], attrib.texcoords[2 * size_t(c.texcoord_index) + 1]};
        bool has_normal = false;
        if (c.normal_index >= 0) {
          const float* n = &attrib.normals[3 * size_t(c.normal_index)];
          glm::vec3 normal(n[0], n[1], n[2]);
          float length = glm::length(normal);
          if (length > 0) {
            v.normal = normal / length;
            has_normal = true;
          }
        }
        mesh.vertices.push_back(v);
        file_normal.push_back(has_normal);
      }
      mesh.indices.push_back(it->second);
    }
    sub.index_count = uint32_t(mesh.indices.size()) - sub.first_index;
    if (material >= 0) {
      const tinyobj::material_t& m = materials[size_t(material)];
      sub.name = m.name;
      sub.color = {m.diffuse[0], m.diffuse[1], m.diffuse[2]};
      if (!m.diffuse_texname.empty()) {
        const std::string& source = mtl.source(size_t(material));
        fs::path file = mtl.directory_of(source) / m.diffuse_texname;
        auto [it, fresh] = texture_of.try_emplace(file, int(mesh.textures.size()));
        if (fresh) {
          std::error_code ec;
          if (!fs::is_regular_file(file, ec)) throw Error(where + ": texture " + quote(m.diffuse_texname) + " (from " + source + ") not found");
          try {
            mesh.textures.push_back(read_image(file));
          } catch (const Error& e) {
            throw Error(where + ": " + e.what());
          }
        }
        sub.texture = it->second;
      }
    }
    mesh.submeshes.push_back(sub);
  }

  // Vertices without a normal in the file get area-weighted ones from their triangles.
  if (std::find(file_normal.begin(), file_normal.end(), false) != file_normal.end()) {
    std::vector<glm::vec3> from_file(mesh.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i) from_file[i] = mesh.vertices[i].normal;
    compute_normals(mesh);
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
      if (file_normal[i]) mesh.vertices[i].normal = from_file[i];
  }
  validate(mesh, where);
  return mesh;
}

}  // namespace nvs::data
