#pragma once
// What every category's generator works with: the shape's random stream, the thinnest a
// structural part may be, materials (colours drawn from a finish, maybe a procedural texture)
// and the parts added under them. build() gives one submesh per material, in creation order.
//
// Draw at most one random number per expression: C++ leaves the order in which function
// arguments (and operands of + or *) are evaluated unspecified, and the shapes must not depend
// on the compiler.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mesh.hpp"
#include "shape_random.hpp"

namespace nvs::data {

// Materials of surface details (screens, keys, handles, drivers, windows) end their name with
// this: such parts sit on a structural part and may be thinner than the voxel grid resolves;
// every other part is at least min_thickness thick.
inline constexpr std::string_view kDetailSuffix = "_detail";

enum class Finish { wood, metal, fabric, plastic, vivid, dark, light, glass };

class ShapeBuilder {
 public:
  ShapeBuilder(uint64_t stream, float min_thickness) : rng(stream), min_thickness_(min_thickness) {}

  ShapeRng rng;
  float min_thickness() const { return min_thickness_; }
  float thick(float t) const { return t > min_thickness_ ? t : min_thickness_; }
  // For round parts: a radius whose polygon (8 sides or more) is at least min_thickness across
  // its flats (1 / cos(pi / 8) = 1.082).
  float radius(float r) const { return thick(2 * r) / 2 * 1.085f; }

  glm::vec3 color(Finish finish);  // drawn from the finish's range of hues and values
  // A material whose colour is drawn from `finish`; with probability `texture_chance` it gets a
  // procedural texture suited to the finish.
  int material(const std::string& name, Finish finish, double texture_chance = 0);
  int material(const std::string& name, glm::vec3 color);
  // Materials for surface details (kDetailSuffix is appended to the name).
  int detail(const std::string& name, Finish finish, double texture_chance = 0) { return material(name + std::string(kDetailSuffix), finish, texture_chance); }
  int detail(const std::string& name, glm::vec3 color) { return material(name + std::string(kDetailSuffix), color); }
  void add(int material, const Mesh& part);
  Mesh build() const;

 private:
  struct Group {
    std::string name;
    glm::vec3 color;
    int texture;
    Mesh geometry;
  };
  float min_thickness_;
  std::vector<Group> groups_;
  std::vector<Image> textures_;
};

}  // namespace nvs::data
