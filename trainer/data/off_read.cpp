// read_off: Geomview's Object File Format as ModelNet and Princeton's benchmark use it. A header
// "[ST][C][N]OFF" (texture coordinates, colours, normals per vertex), the vertex, face and edge
// counts (on the header line or the next), one vertex per line and one polygon per line
// ("n i0 ... i(n-1)", maybe followed by a colour), '#' comments. Polygons become triangle fans;
// normals come from the file (NOFF) or from the triangles; colours are ignored.
#include <glm/geometric.hpp>

#include "engine/error.hpp"
#include "file_io.hpp"
#include "mesh_io.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

namespace {

// The shortest lines a vertex ("0 0 0\n") and a face ("3 0 1 2\n") can take, to refuse
// headers that claim more than the file can hold before anything is allocated.
constexpr uint64_t kMinVertexBytes = 6, kMinFaceBytes = 8;

struct OffHeader {
  bool uvs = false, colors = false, normals = false;
};

// Non-empty lines with comments removed, and errors that name the line.
class OffLines {
 public:
  OffLines(std::string_view text, const std::string& where) : lines_(text), where_(where) {}

  bool next(std::vector<std::string_view>& words) {
    std::string_view line;
    while (lines_.next(line)) {
      words = split_words(strip_comment(line));
      if (!words.empty()) return true;
    }
    return false;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(where_ + ": line " + std::to_string(lines_.number()) + ": " + what);
  }
  float number(std::string_view word) const {
    float v;
    if (!parse_float(word, v)) fail("cannot read " + quote(word) + " as a number");
    return v;
  }
  int64_t count(std::string_view word) const {
    int64_t n;
    if (!parse_int(word, n) || n < 0) fail("cannot read " + quote(word) + " as a count");
    return n;
  }

 private:
  TextLines lines_;
  const std::string& where_;
};

}  // namespace

Mesh read_off(const fs::path& path) {
  const std::string where = path.string();
  const std::string text = read_file_bytes(path);
  OffLines lines(text, where);
  std::vector<std::string_view> words;
  if (!lines.next(words)) throw Error(where + ": empty file, not an OFF file");

  // Some writers glue the counts to the keyword ("OFF8 6 0").
  std::string_view keyword = words[0];
  size_t off = keyword.find("OFF");
  if (off == std::string_view::npos) throw Error(where + ": not an OFF file (it starts with " + quote(keyword, 40) + ")");
  std::string_view prefix = keyword.substr(0, off);
  auto take = [&prefix](std::string_view flag) {
    bool present = prefix.substr(0, flag.size()) == flag;
    if (present) prefix.remove_prefix(flag.size());
    return present;
  };
  OffHeader header;
  header.uvs = take("ST");
  header.colors = take("C");
  header.normals = take("N");
  if (!prefix.empty()) throw Error(where + ": unsupported OFF variant " + quote(keyword) + " (only 3-D [ST][C][N]OFF)");
  std::vector<std::string_view> counts(words.begin() + 1, words.end());
  if (keyword.size() > off + 3) counts.insert(counts.begin(), keyword.substr(off + 3));
  if (counts.empty() && !lines.next(counts)) throw Error(where + ": the file ends before the vertex and face counts");
  if (counts.size() < 2) lines.fail("expected the vertex, face and edge counts");
  const int64_t vertex_count = lines.count(counts[0]), face_count = lines.count(counts[1]);
  if (uint64_t(vertex_count) > text.size() / kMinVertexBytes || uint64_t(face_count) > text.size() / kMinFaceBytes ||
      uint64_t(vertex_count) * kMinVertexBytes + uint64_t(face_count) * kMinFaceBytes > text.size())
    throw Error(where + ": the header claims " + std::to_string(vertex_count) + " vertices and " + std::to_string(face_count) +
                " faces, more than a file of " + std::to_string(text.size()) + " bytes can hold");

  Mesh mesh;
  mesh.vertices.resize(size_t(vertex_count));
  // Exactly as many numbers as the header says a vertex has (a colour is RGB or RGBA), so a
  // file with fewer vertices than its header claims is caught at its first face line.
  const size_t columns = 3 + (header.normals ? 3 : 0) + (header.uvs ? 2 : 0);
  const std::string expected = header.colors ? std::to_string(columns + 3) + " or " + std::to_string(columns + 4) : std::to_string(columns);
  for (Vertex& v : mesh.vertices) {
    size_t done = size_t(&v - mesh.vertices.data());
    if (!lines.next(words))
      throw Error(where + ": the file ends after " + std::to_string(done) + " of " + std::to_string(vertex_count) + " vertices");
    bool fits = header.colors ? words.size() == columns + 3 || words.size() == columns + 4 : words.size() == columns;
    if (!fits)
      lines.fail("vertex " + std::to_string(done) + " has " + std::to_string(words.size()) + " numbers, expected " + expected + " (fewer vertices than the header's " +
                 std::to_string(vertex_count) + "?)");
    v.position = {lines.number(words[0]), lines.number(words[1]), lines.number(words[2])};
    if (header.normals) {
      glm::vec3 n(lines.number(words[3]), lines.number(words[4]), lines.number(words[5]));
      float length = glm::length(n);
      v.normal = length > 0 ? n / length : glm::vec3(0, 1, 0);
    }
    // Texture coordinates come last, after any colour, which is checked but not used.
    for (size_t i = 3 + (header.normals ? 3 : 0); i < words.size(); ++i) lines.number(words[i]);
    if (header.uvs) v.uv = {lines.number(words[words.size() - 2]), lines.number(words.back())};
  }

  for (int64_t f = 0; f < face_count; ++f) {
    if (!lines.next(words))
      throw Error(where + ": the file ends after " + std::to_string(f) + " of " + std::to_string(face_count) + " faces");
    int64_t n = lines.count(words[0]);
    if (n < 3) lines.fail("a face needs 3 or more vertices, this one has " + std::to_string(n));
    if (words.size() < size_t(n) + 1)
      lines.fail("the face lists " + std::to_string(n) + " vertices but has " + std::to_string(words.size() - 1) + " indices");
    std::vector<uint32_t> polygon;
    for (int64_t i = 1; i <= n; ++i) {
      int64_t index = lines.count(words[size_t(i)]);
      if (index >= vertex_count)
        lines.fail("face refers to vertex " + std::to_string(index) + " of " + std::to_string(vertex_count) + " (indices start at 0)");
      polygon.push_back(uint32_t(index));
    }
    for (size_t i = 1; i + 1 < polygon.size(); ++i) mesh.indices.insert(mesh.indices.end(), {polygon[0], polygon[i], polygon[i + 1]});
  }
  if (lines.next(words))
    lines.fail("more data than the header's " + std::to_string(vertex_count) + " vertices and " + std::to_string(face_count) + " faces");

  Submesh sub;
  sub.index_count = uint32_t(mesh.indices.size());
  mesh.submeshes.push_back(sub);
  if (!header.normals) compute_normals(mesh);
  validate(mesh, where);
  return mesh;
}

}  // namespace nvs::data
