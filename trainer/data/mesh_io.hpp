#pragma once
// Mesh files: Wavefront OBJ (+MTL and diffuse textures, through tinyobjloader), OFF, and
// binary or ASCII STL, chosen by the file's extension. Every failure is an nvs::Error whose
// one-line message names the file and the problem (truncated, corrupt, missing texture, no
// triangles ...).
#include <filesystem>

#include "mesh.hpp"

namespace nvs::data {

Mesh read_mesh(const std::filesystem::path& path);
Mesh read_obj(const std::filesystem::path& path);
Mesh read_off(const std::filesystem::path& path);
Mesh read_stl(const std::filesystem::path& path);

// Writes DIR/STEM.obj, DIR/STEM.mtl (one material per submesh) and DIR/STEM_texN.png per
// texture; read_obj of the result gives the same mesh back.
void write_obj(const Mesh& mesh, const std::filesystem::path& dir, const std::string& stem = "model");

}  // namespace nvs::data
