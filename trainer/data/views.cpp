#include "views.hpp"

#include <array>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <string>

#include "engine/error.hpp"

namespace nvs::data {

// The one view table (DESIGN.md section 6). The first 11 are the views the model chooses
// among: elevation 0 at azimuths 0, 60, 120; +30 at 0, 90, 180, 270; +60 at 45, 135, 225, 315.
// The other 13 complete the sphere: the diametric opposites of the 11 ((e, a) -> (-e, a + 180))
// and the two poles.
static constexpr std::array<View, 24> kViews = {{
    {0, 0}, {60, 0}, {120, 0},                                   // equator
    {0, 30}, {90, 30}, {180, 30}, {270, 30},                     // +30
    {45, 60}, {135, 60}, {225, 60}, {315, 60},                   // +60
    {180, 0}, {240, 0}, {300, 0},                                // opposites on the equator
    {180, -30}, {270, -30}, {0, -30}, {90, -30},                 // opposites of +30
    {225, -60}, {315, -60}, {45, -60}, {135, -60},               // opposites of +60
    {0, 90}, {0, -90},                                           // poles
}};

std::span<const View> view_set(int count) {
  if (count != 11 && count != 24) throw Error("view set of " + std::to_string(count) + " views: 11 or 24 expected");
  return std::span<const View>(kViews.data(), size_t(count));
}

static float rad(float deg) { return deg * glm::pi<float>() / 180.0f; }

glm::vec3 camera_position(const View& v, float distance) {
  float a = rad(v.azimuth), e = rad(v.elevation);
  return distance * glm::vec3(std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a));
}

// d/de of the position direction: world up projected onto the image plane, and at the poles
// the limit of that as the elevation approaches them.
glm::vec3 camera_up(const View& v) {
  float a = rad(v.azimuth), e = rad(v.elevation);
  return glm::normalize(glm::vec3(-std::sin(e) * std::sin(a), std::cos(e), -std::sin(e) * std::cos(a)));
}

glm::mat4 view_matrix(const View& v, const Camera& cam) {
  return glm::lookAtRH(camera_position(v, cam.distance), glm::vec3(0.0f), camera_up(v));
}

glm::mat4 projection_matrix(const Camera& cam, float near, float far) {
  glm::mat4 p = glm::perspectiveRH_ZO(rad(cam.fov), 1.0f, near, far);
  p[1][1] = -p[1][1];  // Vulkan's framebuffer y points down; keep world up at the image's top
  return p;
}

int nearest_view(glm::vec3 position, std::span<const View> views) {
  glm::vec3 dir = glm::normalize(position);
  int best = 0;
  float best_dot = -2;
  for (int i = 0; i < int(views.size()); ++i) {
    float d = glm::dot(dir, camera_position(views[size_t(i)], 1.0f));
    if (d > best_dot + 1e-6f) best_dot = d, best = i;
  }
  return best;
}

}  // namespace nvs::data
