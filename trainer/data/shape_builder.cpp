#include "shape_builder.hpp"

#include <cmath>

#include "shape_textures.hpp"

namespace nvs::data {

namespace {

glm::vec3 hsv(float h, float s, float v) {
  h = (h - std::floor(h)) * 6.0f;
  int sector = int(h) % 6;
  float f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  switch (sector) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
  }
}

}  // namespace

glm::vec3 ShapeBuilder::color(Finish finish) {
  float h = rng.uniform(0, 1), s = rng.uniform(0, 1), v = rng.uniform(0, 1);
  switch (finish) {
    case Finish::wood: return hsv(0.05f + 0.07f * h, 0.35f + 0.35f * s, 0.25f + 0.55f * v);
    case Finish::metal:  // steel, aluminium, black, now and then brass
      if (s < 0.15f) return hsv(0.11f + 0.03f * h, 0.5f, 0.55f + 0.3f * v);
      return hsv(h, 0.08f * s, v < 0.2f ? 0.08f + 0.1f * v : 0.4f + 0.45f * v);
    case Finish::fabric: return hsv(h, 0.15f + 0.45f * s, 0.25f + 0.6f * v);
    case Finish::plastic:
      if (s < 0.5f) return hsv(h, 0.04f * s, v < 0.5f ? 0.05f + 0.3f * v : 0.55f + 0.4f * v);
      return hsv(h, 0.4f + 0.5f * s, 0.5f + 0.45f * v);
    case Finish::vivid: return hsv(h, 0.6f + 0.4f * s, 0.6f + 0.4f * v);
    case Finish::dark: return hsv(h, 0.3f * s, 0.03f + 0.12f * v);
    case Finish::light: return hsv(h, 0.3f * s, 0.75f + 0.25f * v);
    case Finish::glass: return hsv(0.5f + 0.15f * h, 0.2f + 0.3f * s, 0.1f + 0.2f * v);
  }
  return glm::vec3(0.5f);
}

int ShapeBuilder::material(const std::string& name, Finish finish, double texture_chance) {
  glm::vec3 base = color(finish);
  if (!rng.chance(texture_chance)) return material(name, base);
  // The second colour: a darker shade of the first, or (for patterned cloth and plastic) another
  // colour of the same finish.
  Pattern pattern;
  glm::vec3 other;
  if (finish == Finish::wood) {
    pattern = rng.chance(0.8) ? Pattern::grain : Pattern::noise;
    other = base * rng.uniform(0.45f, 0.75f);
  } else {
    pattern = Pattern(rng.pick(3));
    bool two_colours = (finish == Finish::fabric || finish == Finish::plastic || finish == Finish::vivid) && rng.chance(0.6);
    other = two_colours ? color(finish) : base * rng.uniform(0.4f, 0.8f);
  }
  textures_.push_back(pattern_texture(rng, pattern, base, other));
  // The diffuse colour multiplies the texture (MTL's Kd times map_Kd, as the renderer does it).
  groups_.push_back({name, glm::vec3(1.0f), int(textures_.size() - 1), {}});
  return int(groups_.size() - 1);
}

int ShapeBuilder::material(const std::string& name, glm::vec3 c) {
  groups_.push_back({name, c, -1, {}});
  return int(groups_.size() - 1);
}

void ShapeBuilder::add(int material, const Mesh& part) { append(groups_[size_t(material)].geometry, part); }

Mesh ShapeBuilder::build() const {
  Mesh mesh;
  std::vector<int> texture_index(textures_.size(), -1);  // only textures that a used group refers to
  for (const Group& g : groups_) {
    if (g.geometry.indices.empty()) continue;
    int texture = -1;
    if (g.texture >= 0) {
      int& t = texture_index[size_t(g.texture)];
      if (t < 0) {
        t = int(mesh.textures.size());
        mesh.textures.push_back(textures_[size_t(g.texture)]);
      }
      texture = t;
    }
    uint32_t first = uint32_t(mesh.indices.size());
    append(mesh, g.geometry);  // geometry only: parts carry no submeshes or textures
    mesh.submeshes.push_back({first, uint32_t(g.geometry.indices.size()), g.color, texture, g.name});
  }
  return mesh;
}

}  // namespace nvs::data
