#version 450
// The renderer's vertex stage: object coordinates are world coordinates (the mesh is
// normalised to the unit cube at the origin); the camera's view-projection comes per view.
layout(push_constant) uniform Push {
  mat4 view_proj;
  vec4 eye;    // camera position, also the point light's
  vec4 color;  // rgb: the submesh's diffuse colour; a: 1 where a texture modulates it
} pc;

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(location = 0) out vec3 world;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 tex_uv;

void main() {
  world = position;
  world_normal = normal;
  tex_uv = uv;
  gl_Position = pc.view_proj * vec4(position, 1.0);
}
