// read_stl: binary STL (80-byte header, a little-endian uint32 triangle count, 50 bytes per
// triangle) or ASCII STL (solid / facet normal / outer loop / vertex x3 / endloop / endfacet /
// endsolid). A file is binary when its size is exactly 84 + 50 n, even if its header starts with
// "solid" as many exporters write it. STL repeats every corner, so equal corners are welded;
// each facet keeps its flat normal (the file's, or from the winding where the file has none), so
// corners weld where both the position and the facet normal agree.
#include <bit>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <unordered_map>

#include "engine/error.hpp"
#include "file_io.hpp"
#include "mesh_io.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

namespace {

static_assert(std::endian::native == std::endian::little, "binary STL is read by memcpy of little-endian floats");

constexpr size_t kHeaderBytes = 84, kTriangleBytes = 50;

// Builds the mesh facet by facet, welding equal (position, normal) corners.
class FacetWelder {
 public:
  void add(glm::vec3 file_normal, const glm::vec3 (&corners)[3]) {
    glm::vec3 n = file_normal;
    if (!(glm::length(n) > 0) || !std::isfinite(n.x + n.y + n.z)) n = glm::cross(corners[1] - corners[0], corners[2] - corners[0]);
    float length = glm::length(n);
    n = length > 0 ? n / length : glm::vec3(0, 1, 0);
    for (const glm::vec3& p : corners) {
      Key key{bits(p.x), bits(p.y), bits(p.z), bits(n.x), bits(n.y), bits(n.z)};
      auto [it, fresh] = index_.try_emplace(key, uint32_t(mesh_.vertices.size()));
      if (fresh) mesh_.vertices.push_back(Vertex{p, n, glm::vec2(0.0f)});
      mesh_.indices.push_back(it->second);
    }
  }

  Mesh finish(const std::string& where) {
    Submesh sub;
    sub.index_count = uint32_t(mesh_.indices.size());
    mesh_.submeshes.push_back(sub);
    validate(mesh_, where);
    return std::move(mesh_);
  }

 private:
  struct Key {
    uint32_t v[6];
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = 1469598103934665603ull;
      for (uint32_t x : k.v) h = (h ^ x) * 1099511628211ull;
      return size_t(h);
    }
  };
  static uint32_t bits(float x) { return std::bit_cast<uint32_t>(x == 0.0f ? 0.0f : x); }  // -0 welds with +0

  Mesh mesh_;
  std::unordered_map<Key, uint32_t, KeyHash> index_;
};

Mesh read_binary_stl(const std::string& bytes, uint32_t count, const std::string& where) {
  FacetWelder welder;
  const char* p = bytes.data() + kHeaderBytes;
  for (uint32_t t = 0; t < count; ++t, p += kTriangleBytes) {
    float f[12];
    std::memcpy(f, p, sizeof f);
    glm::vec3 corners[3] = {{f[3], f[4], f[5]}, {f[6], f[7], f[8]}, {f[9], f[10], f[11]}};
    welder.add({f[0], f[1], f[2]}, corners);
  }
  return welder.finish(where);
}

// The words of an ASCII STL with their line numbers; the name after "solid" and "endsolid" is
// skipped with the rest of its line.
class StlWords {
 public:
  StlWords(std::string_view text, const std::string& where) : lines_(text), where_(where) {}

  bool next(std::string_view& word) {
    while (at_ == words_.size()) {
      std::string_view line;
      if (!lines_.next(line)) return false;
      words_ = split_words(line);
      at_ = 0;
    }
    word = words_[at_++];
    if (word == "solid" || word == "endsolid") at_ = words_.size();
    return true;
  }
  // The next word, which must be `keyword`; `inside` says what a file that ends here was cut in.
  void expect(std::string_view keyword, const char* inside) {
    std::string_view word;
    if (!next(word)) cut_off(inside);
    if (word != keyword) fail("expected '" + std::string(keyword) + "', found " + quote(word, 40));
  }
  float number(const char* inside) {
    std::string_view word;
    if (!next(word)) cut_off(inside);
    float v;
    if (!parse_float(word, v)) fail("cannot read '" + std::string(word.substr(0, 40)) + "' as a number");
    return v;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(where_ + ": line " + std::to_string(lines_.number()) + ": " + what);
  }
  [[noreturn]] void cut_off(const char* inside) const {
    throw Error(where_ + ": the file ends inside " + inside + " (line " + std::to_string(lines_.number()) + "; cut off?)");
  }

 private:
  TextLines lines_;
  const std::string& where_;
  std::vector<std::string_view> words_;
  size_t at_ = 0;
};

Mesh read_ascii_stl(std::string_view text, const std::string& where) {
  FacetWelder welder;
  StlWords words(text, where);
  std::string_view word;
  while (words.next(word)) {  // one or more solids
    if (word != "solid") words.fail("expected 'solid', found " + quote(word, 40));
    while (true) {
      if (!words.next(word)) words.cut_off("a solid (no 'endsolid')");
      if (word == "endsolid") break;
      if (word != "facet") words.fail("expected 'facet' or 'endsolid', found " + quote(word, 40));
      words.expect("normal", "a facet");
      glm::vec3 normal;
      for (int i = 0; i < 3; ++i) normal[i] = words.number("a facet");
      words.expect("outer", "a facet");
      words.expect("loop", "a facet");
      std::vector<glm::vec3> loop;
      while (true) {
        if (!words.next(word)) words.cut_off("a facet");
        if (word == "endloop") break;
        if (word != "vertex") words.fail("expected 'vertex' or 'endloop', found " + quote(word, 40));
        glm::vec3 p;
        for (int i = 0; i < 3; ++i) p[i] = words.number("a facet");
        loop.push_back(p);
      }
      if (loop.size() < 3) words.fail("a facet has " + std::to_string(loop.size()) + " vertices, needs 3");
      words.expect("endfacet", "a facet");
      for (size_t i = 1; i + 1 < loop.size(); ++i) welder.add(normal, {loop[0], loop[i], loop[i + 1]});
    }
  }
  return welder.finish(where);
}

bool starts_with_solid(std::string_view bytes) {
  size_t i = bytes.find_first_not_of(" \t\r\n");
  return i != std::string_view::npos && bytes.substr(i, 5) == "solid";
}

}  // namespace

Mesh read_stl(const fs::path& path) {
  const std::string where = path.string();
  const std::string bytes = read_file_bytes(path);
  if (bytes.size() >= kHeaderBytes) {
    uint32_t count;
    std::memcpy(&count, bytes.data() + 80, 4);
    uint64_t expected = kHeaderBytes + uint64_t(count) * kTriangleBytes;
    if (bytes.size() == expected) return read_binary_stl(bytes, count, where);
    // Text has no zero bytes; a binary file almost always has some (in the count, the
    // attribute words, or small floats).
    if (!(starts_with_solid(bytes) && bytes.find('\0') == std::string::npos))
      throw Error(where + ": a binary STL of " + std::to_string(count) + " triangles has " + std::to_string(expected) +
                  " bytes, this file has " + std::to_string(bytes.size()) + " (truncated or corrupt)");
  } else if (!starts_with_solid(bytes)) {
    throw Error(where + ": " + std::to_string(bytes.size()) + " bytes, too short for a binary STL and not an ASCII one");
  }
  return read_ascii_stl(bytes, where);
}

}  // namespace nvs::data
