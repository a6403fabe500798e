#pragma once
// The view sphere: the one table of viewpoints (DESIGN.md section 6) and the camera that looks
// from each of them. Angles in degrees. Camera position (PyTorch3D's convention):
// d * (cos e sin a, sin e, cos e cos a), looking at the origin, up +y (at the poles, the limit of
// the up vector as the elevation approaches them).
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <span>

namespace nvs::data {

struct View {
  float azimuth = 0, elevation = 0;  // degrees
};

// The 24 views of the full sphere, or the 11 the model chooses among (the first 11 of the 24:
// the 24 list them first). Throws nvs::Error for any other count.
std::span<const View> view_set(int count);

struct Camera {
  float distance = 1.8f;  // from the origin; the unit cube's bounding sphere fits a 60 deg view
  float fov = 60.0f;      // vertical field of view, degrees
};

glm::vec3 camera_position(const View& v, float distance);
glm::vec3 camera_up(const View& v);
glm::mat4 view_matrix(const View& v, const Camera& cam);  // world -> camera (right-handed, -z ahead)
// Camera -> Vulkan clip space (y down in the image, depth 0..1), square image.
glm::mat4 projection_matrix(const Camera& cam, float near = 0.05f, float far = 10.0f);

// The index in `views` (a view set, or its first entries: a model's) of the view nearest in
// direction to a camera position; ties by index.
int nearest_view(glm::vec3 camera_position, std::span<const View> views);

}  // namespace nvs::data
