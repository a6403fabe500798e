#include "shapes.hpp"

#include <algorithm>
#include <array>

#include "engine/error.hpp"
#include "shape_categories.hpp"

namespace nvs::data {

namespace {

struct Category {
  std::string_view name;
  void (*build)(ShapeBuilder&);
};

// The paper's order: 3D-R2N2's 13 ShapeNet categories by synset id (02691156 airplane ... 04530566
// watercraft).
constexpr std::array<Category, 13> kCategories = {{
    {"airplane", build_airplane},
    {"bench", build_bench},
    {"cabinet", build_cabinet},
    {"car", build_car},
    {"chair", build_chair},
    {"display", build_display},
    {"lamp", build_lamp},
    {"speaker", build_speaker},
    {"rifle", build_rifle},
    {"sofa", build_sofa},
    {"table", build_table},
    {"telephone", build_telephone},
    {"watercraft", build_watercraft},
}};

constexpr std::array<std::string_view, 13> kNames = [] {
  std::array<std::string_view, 13> names{};
  for (size_t i = 0; i < kCategories.size(); ++i) names[i] = kCategories[i].name;
  return names;
}();

// The voxel grid is 32^3 over the unit cube and fills a cell when its centre is inside, so a
// part thinner than a cell (1/32 ~ 0.031) can fall between centres; parts are kept at least this
// thick relative to the object's longest side.
constexpr float kMinThickness = 0.055f;

float longest_side(const Mesh& mesh) {
  Box b = bounds(mesh);
  glm::vec3 e = b.hi - b.lo;
  return std::max({e.x, e.y, e.z});
}

}  // namespace

std::span<const std::string_view> categories() { return kNames; }

bool is_category(std::string_view name) {
  return std::find(kNames.begin(), kNames.end(), name) != kNames.end();
}

std::string category_list() {
  std::string known;
  for (std::string_view n : kNames) known += (known.empty() ? "" : ", ") + std::string(n);
  return known;
}

Mesh make_shape(std::string_view category, uint64_t index, uint64_t seed) {
  auto it = std::find_if(kCategories.begin(), kCategories.end(), [&](const Category& c) { return c.name == category; });
  if (it == kCategories.end()) {
    throw Error("unknown category " + quote(category) + " (known: " + category_list() + ")");
  }
  // Generators work in units of about the object's size; the minimum thickness is relative to
  // the longest side, which is known only once the object is built, so an object whose longest
  // side came out over 1 is built again (the same random draws) with thicker thin parts.
  uint64_t stream = shape_stream(category, index, seed);
  float min_thickness = kMinThickness;
  Mesh mesh;
  for (int attempt = 0; attempt < 4; ++attempt) {
    ShapeBuilder builder(stream, min_thickness);
    it->build(builder);
    mesh = builder.build();
    float needed = kMinThickness * longest_side(mesh);
    if (needed <= min_thickness) break;
    min_thickness = needed * 1.01f;
  }
  normalize_to_unit_cube(mesh);
  return mesh;
}

}  // namespace nvs::data
