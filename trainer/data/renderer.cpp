#include "renderer.hpp"

#include <cstddef>
#include <algorithm>
#include <cstring>
#include <glm/gtc/type_ptr.hpp>

#include "engine/context.hpp"
#include "engine/error.hpp"
#include "engine/raster.hpp"
#include "shader_registry.hpp"

namespace nvs::data {

// Matches the push-constant block of shaders/render_mesh.{vert,frag}.
struct Push {
  glm::mat4 view_proj;
  glm::vec4 eye;
  glm::vec4 color;  // a: 1 where textured
};
static_assert(sizeof(Push) == 96);
static_assert(sizeof(Vertex) == 32 && offsetof(Vertex, normal) == 12 && offsetof(Vertex, uv) == 24);

static constexpr int kTileColumns = 6;  // 24 views: 6 x 4 tiles

Renderer::Renderer(Context& ctx, RenderOptions options) : options_(options) {
  if (options_.size < 8 || options_.size > 1024) throw Error("render size " + std::to_string(options_.size) + " px: 8 to 1024 expected");
  RasterDesc d;
  d.name = "renderer";
  d.vertex_spirv = shaders::spirv("render_mesh_vert");
  d.fragment_spirv = shaders::spirv("render_mesh_frag");
  d.vertex_stride = sizeof(Vertex);
  d.attributes = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(Vertex, position))},
                  {1, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(Vertex, normal))},
                  {2, 0, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(Vertex, uv))}};
  d.push_bytes = sizeof(Push);
  d.width = uint32_t(options_.size * kTileColumns);
  d.height = uint32_t(options_.size * (kMaxViews / kTileColumns));
  d.samples = uint32_t(options_.samples);
  raster_ = std::make_unique<Raster>(ctx, d);
  const uint8_t white[4] = {255, 255, 255, 255};
  plain_ = raster_->texture(1, 1, white);  // bound where a submesh has no texture
}

Renderer::~Renderer() = default;

int Renderer::samples() const { return int(raster_->samples()); }

void unpremultiply(Image& im) {
  for (size_t i = 0; i < im.rgba.size(); i += 4) {
    const unsigned a = im.rgba[i + 3];
    for (int c = 0; c < 3; ++c) im.rgba[i + c] = a == 0 ? 0 : uint8_t(std::min(255u, (im.rgba[i + c] * 255u + a / 2) / a));
  }
}

std::vector<Image> Renderer::render(const Mesh& mesh, std::span<const View> views, const std::string& what) {
  validate(mesh, what);
  if (views.empty() || views.size() > size_t(kMaxViews))
    throw Error(what + ": " + std::to_string(views.size()) + " views asked for; 1 to " + std::to_string(kMaxViews) + " per render");
  for (const Image& t : mesh.textures)
    if (t.width <= 0 || t.height <= 0) throw Error(what + ": a texture is empty");

  auto as_bytes = [](const auto& v) { return std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(v.data()), v.size() * sizeof(v[0])); };
  auto vertices = raster_->upload(as_bytes(mesh.vertices));
  auto indices = raster_->upload(as_bytes(mesh.indices));
  std::vector<std::shared_ptr<RasterTexture>> textures;
  for (const Image& t : mesh.textures) textures.push_back(raster_->texture(uint32_t(t.width), uint32_t(t.height), t.rgba));

  const uint32_t s = uint32_t(options_.size);
  const glm::mat4 proj = projection_matrix(options_.camera);
  raster_->begin();
  for (size_t v = 0; v < views.size(); ++v) {
    raster_->viewport(uint32_t(v % kTileColumns) * s, uint32_t(v / kTileColumns) * s, s, s);
    Push push;
    push.view_proj = proj * view_matrix(views[v], options_.camera);
    push.eye = glm::vec4(camera_position(views[v], options_.camera.distance), 1.0f);
    for (const Submesh& sub : mesh.submeshes) {
      const bool textured = sub.texture >= 0;
      push.color = glm::vec4(sub.color, textured ? 1.0f : 0.0f);
      raster_->draw(*vertices, *indices, sub.first_index, sub.index_count, textured ? *textures[size_t(sub.texture)] : *plain_, &push, sizeof push);
    }
  }
  std::vector<uint8_t> atlas = raster_->end();

  // Cut the tiles out and undo the resolve's premultiplication by coverage.
  const size_t row_bytes = size_t(raster_->width()) * 4;
  std::vector<Image> out;
  for (size_t v = 0; v < views.size(); ++v) {
    Image im = make_image(int(s), int(s));
    const size_t x0 = (v % kTileColumns) * s, y0 = (v / kTileColumns) * s;
    for (uint32_t y = 0; y < s; ++y) std::memcpy(im.pixel(0, int(y)), atlas.data() + (y0 + y) * row_bytes + x0 * 4, size_t(s) * 4);
    unpremultiply(im);
    out.push_back(std::move(im));
  }
  return out;
}

}  // namespace nvs::data
