// read_mesh: the reader for the file's extension, in any letter case.
#include "mesh_io.hpp"

#include <algorithm>
#include <cctype>

#include "engine/error.hpp"

namespace nvs::data {

Mesh read_mesh(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".obj") return read_obj(path);
  if (ext == ".off") return read_off(path);
  if (ext == ".stl") return read_stl(path);
  throw Error(path.string() + ": unsupported mesh format (obj, off, stl)");
}

}  // namespace nvs::data
