// read_mesh: the reader for the file's extension, in any letter case.
#include "mesh_io.hpp"


#include "engine/error.hpp"
#include "file_io.hpp"

namespace nvs::data {

Mesh read_mesh(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".obj") return read_obj(path);
  if (ext == ".off") return read_off(path);
  if (ext == ".stl") return read_stl(path);
  throw Error(path.string() + ": unsupported mesh format (obj, off, stl)");
}

}  // namespace nvs::data
