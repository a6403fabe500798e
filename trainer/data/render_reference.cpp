#include "render_reference.hpp"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <limits>

namespace nvs::data {

// Vulkan's standard sample positions for 4 samples, in a pixel.
static constexpr float kSamples[4][2] = {{0.375f, 0.125f}, {0.875f, 0.375f}, {0.125f, 0.625f}, {0.625f, 0.875f}};

static float wrap(float x) { return x - std::floor(x); }

// Bilinear, repeating, texel centres at half-integers: what the renderer's sampler does.
static glm::vec3 sample_bilinear(const Image& t, glm::vec2 st) {
  float x = wrap(st.x) * float(t.width) - 0.5f, y = wrap(st.y) * float(t.height) - 0.5f;
  int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  float fx = x - float(x0), fy = y - float(y0);
  auto texel = [&](int xi, int yi) {
    xi = ((xi % t.width) + t.width) % t.width;
    yi = ((yi % t.height) + t.height) % t.height;
    const uint8_t* p = t.pixel(xi, yi);
    return glm::vec3(p[0], p[1], p[2]) / 255.0f;
  };
  return (1 - fy) * ((1 - fx) * texel(x0, y0) + fx * texel(x0 + 1, y0)) + fy * ((1 - fx) * texel(x0, y0 + 1) + fx * texel(x0 + 1, y0 + 1));
}

// shaders/render_mesh.frag on the CPU.
static glm::vec3 phong(glm::vec3 normal, glm::vec3 world, glm::vec3 eye, glm::vec3 texel, bool front) {
  glm::vec3 n = glm::normalize(normal), to_eye = glm::normalize(eye - world);
  if (!front) n = -n;
  float cos_l = glm::dot(n, to_eye);
  glm::vec3 reflected = -to_eye + 2.0f * cos_l * n;
  float spec = cos_l > 0 ? std::pow(std::max(glm::dot(to_eye, reflected), 0.0f), 64.0f) : 0.0f;
  return glm::clamp((0.5f + 0.3f * std::max(cos_l, 0.0f)) * texel + 0.2f * spec, 0.0f, 1.0f);
}

std::vector<Image> render_reference(const Mesh& mesh, std::span<const View> views, const RenderOptions& options) {
  const int s = options.size;
  const glm::mat4 proj = projection_matrix(options.camera);
  std::vector<int> submesh_of(mesh.triangles());
  for (size_t k = 0; k < mesh.submeshes.size(); ++k)
    for (uint32_t t = mesh.submeshes[k].first_index / 3; t < (mesh.submeshes[k].first_index + mesh.submeshes[k].index_count) / 3; ++t)
      submesh_of[t] = int(k);

  std::vector<Image> out;
  for (const View& view : views) {
    const glm::mat4 vp = proj * view_matrix(view, options.camera);
    const glm::vec3 eye = camera_position(view, options.camera.distance);
    std::vector<glm::vec4> clip(mesh.vertices.size());
    for (size_t i = 0; i < clip.size(); ++i) clip[i] = vp * glm::vec4(mesh.vertices[i].position, 1.0f);

    std::vector<float> depth(size_t(s) * s * 4, 1.0f);  // cleared to 1, compare LESS
    std::vector<int> owner(size_t(s) * s * 4, -1);
    for (size_t t = 0; t < mesh.triangles(); ++t) {
      glm::vec3 p[3];
      bool behind = false;
      for (int k = 0; k < 3; ++k) {
        glm::vec4 c = clip[mesh.indices[3 * t + k]];
        if (c.w <= 0) behind = true;
        p[k] = glm::vec3((c.x / c.w * 0.5f + 0.5f) * float(s), (c.y / c.w * 0.5f + 0.5f) * float(s), c.z / c.w);  // framebuffer coords
      }
      if (behind) continue;  // test scenes lie in front of the camera
      float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
      if (area == 0) continue;
      int x_lo = std::max(0, int(std::floor(std::min({p[0].x, p[1].x, p[2].x})))), x_hi = std::min(s - 1, int(std::ceil(std::max({p[0].x, p[1].x, p[2].x}))));
      int y_lo = std::max(0, int(std::floor(std::min({p[0].y, p[1].y, p[2].y})))), y_hi = std::min(s - 1, int(std::ceil(std::max({p[0].y, p[1].y, p[2].y}))));
      for (int y = y_lo; y <= y_hi; ++y)
        for (int x = x_lo; x <= x_hi; ++x)
          for (int k = 0; k < 4; ++k) {
            float sx = float(x) + kSamples[k][0], sy = float(y) + kSamples[k][1];
            float w0 = ((p[1].x - sx) * (p[2].y - sy) - (p[2].x - sx) * (p[1].y - sy)) / area;
            float w1 = ((p[2].x - sx) * (p[0].y - sy) - (p[0].x - sx) * (p[2].y - sy)) / area;
            float w2 = 1 - w0 - w1;
            if (w0 < 0 || w1 < 0 || w2 < 0) continue;
            float z = w0 * p[0].z + w1 * p[1].z + w2 * p[2].z;
            size_t at = (size_t(y) * s + x) * 4 + k;
            if (z < 0 || z >= depth[at]) continue;
            depth[at] = z;
            owner[at] = int(t);
          }
    }

    Image im = make_image(s, s);
    for (int y = 0; y < s; ++y)
      for (int x = 0; x < s; ++x) {
        glm::vec4 sum(0.0f);
        for (int k = 0; k < 4; ++k) {
          int t = owner[(size_t(y) * s + x) * 4 + k];
          if (t < 0) continue;
          // The fragment of triangle t at the pixel centre, perspective-correct.
          const Vertex* v[3];
          glm::vec3 p[3];
          for (int j = 0; j < 3; ++j) {
            v[j] = &mesh.vertices[mesh.indices[3 * size_t(t) + j]];
            glm::vec4 c = clip[mesh.indices[3 * size_t(t) + j]];
            p[j] = glm::vec3((c.x / c.w * 0.5f + 0.5f) * float(s), (c.y / c.w * 0.5f + 0.5f) * float(s), c.w);
          }
          float cx = float(x) + 0.5f, cy = float(y) + 0.5f;
          float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
          float b[3] = {((p[1].x - cx) * (p[2].y - cy) - (p[2].x - cx) * (p[1].y - cy)) / area,
                        ((p[2].x - cx) * (p[0].y - cy) - (p[0].x - cx) * (p[2].y - cy)) / area, 0};
          b[2] = 1 - b[0] - b[1];
          float q[3], qs = 0;
          for (int j = 0; j < 3; ++j) qs += (q[j] = b[j] / p[j].z);
          glm::vec3 world(0.0f), normal(0.0f);
          glm::vec2 uv(0.0f);
          for (int j = 0; j < 3; ++j) {
            world += (q[j] / qs) * v[j]->position;
            normal += (q[j] / qs) * v[j]->normal;
            uv += (q[j] / qs) * v[j]->uv;
          }
          // Vulkan: a = -1/2 sum(x_i y_{i+1} - x_{i+1} y_i) in framebuffer coordinates; with
          // VK_FRONT_FACE_COUNTER_CLOCKWISE a positive a is front-facing.
          bool front = -area > 0;
          const Submesh& sub = mesh.submeshes[size_t(submesh_of[size_t(t)])];
          glm::vec3 texel = sub.color;
          if (sub.texture >= 0) texel *= sample_bilinear(mesh.textures[size_t(sub.texture)], glm::vec2(uv.x, 1.0f - uv.y));
          glm::vec3 rgb = phong(normal, world, eye, texel, front);
          sum += glm::vec4(glm::round(rgb * 255.0f), 255.0f);  // each sample stored as UNORM8
        }
        uint8_t* px = im.pixel(x, y);
        for (int c = 0; c < 4; ++c) px[c] = uint8_t(std::lround(sum[c] / 4.0f));
      }
    unpremultiply(im);
    out.push_back(std::move(im));
  }
  return out;
}

}  // namespace nvs::data
