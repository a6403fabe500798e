// write_obj: STEM.obj with one v/vt/vn triple per mesh vertex and faces that name all three,
// STEM.mtl with one material per submesh, and STEM_texN.png for each texture a submesh uses.
// Numbers are written as the shortest text that reads back as the same float, so read_obj
// gives the mesh back.
#include <set>

#include "engine/error.hpp"
#include "file_io.hpp"
#include "mesh_io.hpp"

namespace nvs::data {

namespace fs = std::filesystem;

namespace {

// Submesh names as they can appear in `usemtl` (tinyobjloader ends a name at white space),
// each unique; empty, unusable or repeated ones are replaced by material_N.
std::vector<std::string> material_names(const Mesh& mesh) {
  std::set<std::string> taken;
  for (const Submesh& s : mesh.submeshes) taken.insert(s.name);
  std::set<std::string> used;
  std::vector<std::string> names;
  int next = 0;
  for (const Submesh& s : mesh.submeshes) {
    std::string name = s.name;
    bool usable = !name.empty() && name.find_first_of(" \t\r\n#") == std::string::npos && !used.count(name);
    if (!usable) {
      do name = "material_" + std::to_string(next++);
      while (taken.count(name) || used.count(name));
    }
    used.insert(name);
    names.push_back(name);
  }
  return names;
}

}  // namespace

void write_obj(const Mesh& mesh, const fs::path& dir, const std::string& stem) {
  const fs::path obj_path = dir / (stem + ".obj");
  validate(mesh, obj_path.string());
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the directory (" + ec.message() + ")");

  // Textures first and the OBJ last, so that an OBJ that exists refers only to files that do.
  std::vector<std::string> names = material_names(mesh);
  std::string mtl;
  std::set<int> written;
  for (size_t i = 0; i < mesh.submeshes.size(); ++i) {
    const Submesh& s = mesh.submeshes[i];
    mtl += "newmtl " + names[i] + "\n";
    append_line(mtl, "Kd", {s.color.r, s.color.g, s.color.b});
    if (s.texture >= 0) {
      std::string file = stem + "_tex" + std::to_string(s.texture) + ".png";
      if (written.insert(s.texture).second) write_png(mesh.textures[size_t(s.texture)], dir / file);
      mtl += "map_Kd " + file + "\n";
    }
    mtl += '\n';
  }
  write_file_atomically(dir / (stem + ".mtl"), mtl);

  std::string obj = "mtllib " + stem + ".mtl\n";
  for (const Vertex& v : mesh.vertices) {
    append_line(obj, "v", {v.position.x, v.position.y, v.position.z});
    append_line(obj, "vt", {v.uv.x, v.uv.y});
    append_line(obj, "vn", {v.normal.x, v.normal.y, v.normal.z});
  }
  for (size_t i = 0; i < mesh.submeshes.size(); ++i) {
    const Submesh& s = mesh.submeshes[i];
    obj += "usemtl " + names[i] + "\n";
    for (uint32_t t = s.first_index; t < s.first_index + s.index_count; t += 3) {
      obj += 'f';
      for (uint32_t c = t; c < t + 3; ++c) {
        std::string n = std::to_string(mesh.indices[c] + 1);
        obj += ' ' + n + '/' + n + '/' + n;
      }
      obj += '\n';
    }
  }
  write_file_atomically(obj_path, obj);
}

}  // namespace nvs::data
