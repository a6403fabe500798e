#version 450
// Phong shading with PyTorch3D's defaults (DESIGN.md section 6), per pixel: a point light at the
// camera with ambient 0.5, diffuse 0.3, specular 0.2; material colours 1, shininess 64.
//   colour = (ka La + kd Ld max(n.l, 0)) * texel + ks Ls max(v.r, 0)^64, no specular where n.l <= 0.
// trainer/data/render_reference.cpp is the same model on the CPU: change both together.
layout(push_constant) uniform Push {
  mat4 view_proj;
  vec4 eye;
  vec4 color;
} pc;

layout(set = 0, binding = 0) uniform sampler2D diffuse_map;

layout(location = 0) in vec3 world;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 tex_uv;

layout(location = 0) out vec4 frag;

void main() {
  vec3 n = normalize(world_normal);
  vec3 to_eye = normalize(pc.eye.xyz - world);
  // Two-sided: a face seen from behind (an open or inconsistently wound mesh from a file) is
  // lit as if its normal faced the camera. Closed meshes never show such faces.
  if (!gl_FrontFacing) n = -n;
  vec3 texel = pc.color.rgb;
  if (pc.color.a > 0.5) texel *= texture(diffuse_map, vec2(tex_uv.x, 1.0 - tex_uv.y)).rgb;  // OBJ v runs up
  float cos_l = dot(n, to_eye);  // the light is at the eye
  vec3 reflected = -to_eye + 2.0 * cos_l * n;
  float spec = cos_l > 0.0 ? pow(max(dot(to_eye, reflected), 0.0), 64.0) : 0.0;
  vec3 rgb = (0.5 + 0.3 * max(cos_l, 0.0)) * texel + 0.2 * spec;
  frag = vec4(clamp(rgb, 0.0, 1.0), 1.0);
}
