#pragma once
// Small procedural textures for the shapes' parts: checkers, stripes, value noise and wood grain
// in two colours. Drawn from the shape's own random stream, so they are as deterministic as the
// geometry.
#include <glm/vec3.hpp>

#include "image.hpp"
#include "shape_random.hpp"

namespace nvs::data {

enum class Pattern { checker, stripes, noise, grain };

// A size x size opaque image mixing colours a and b (linear 0..1) in the pattern; the scale,
// direction and contrast of the pattern are drawn from `rng`.
Image pattern_texture(ShapeRng& rng, Pattern pattern, glm::vec3 a, glm::vec3 b, int size = 64);

}  // namespace nvs::data
