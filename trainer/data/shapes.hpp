#pragma once
// ShapeNet-like objects made procedurally: the paper's 13 categories, each a parametric family
// of closed meshes built from parts with random proportions, optional parts, colours and
// textures. The same (category, index, seed) always gives the same mesh, on every machine.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "mesh.hpp"

namespace nvs::data {

std::span<const std::string_view> categories();  // airplane ... watercraft, in the paper's order
bool is_category(std::string_view name);
std::string category_list();  // "airplane, bench, ...", for messages
// Throws nvs::Error naming the category and listing the known ones if it is unknown. The mesh
// is normalised to the unit cube (normalize_to_unit_cube).
Mesh make_shape(std::string_view category, uint64_t index, uint64_t seed);

}  // namespace nvs::data
