// The renderer on the device against the CPU reference rasteriser (same camera, same Phong
// model, same multisampling), plus absolute checks of the lighting and of the view table.
#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

#include "support.hpp"
#include "trainer/data/render_reference.hpp"
#include "trainer/data/renderer.hpp"
#include "trainer/data/views.hpp"

using namespace nvs::data;

namespace {

// A UV sphere, counter-clockwise seen from outside, smooth normals.
Mesh sphere(glm::vec3 centre, float r, int rings, int segments, glm::vec3 color) {
  Mesh m;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j <= segments; ++j) {
      float th = 3.14159265f * float(i) / float(rings), ph = 2 * 3.14159265f * float(j) / float(segments);
      glm::vec3 n(std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph));
      m.vertices.push_back({centre + r * n, n, glm::vec2(float(j) / float(segments), 1.0f - float(i) / float(rings))});
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      uint32_t a = uint32_t(i * (segments + 1) + j), b = a + 1, c = a + uint32_t(segments + 1), d = c + 1;
      m.indices.insert(m.indices.end(), {a, c, b, b, c, d});
    }
  m.submeshes.push_back({0, uint32_t(m.indices.size()), color, -1, "sphere"});
  return m;
}

Image checker(int n, int cell) {
  Image t = make_image(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      bool on = ((x / cell) + (y / cell)) % 2;
      uint8_t* p = t.pixel(x, y);
      p[0] = on ? 230 : 40, p[1] = on ? 200 : 90, p[2] = on ? 60 : 160, p[3] = 255;
    }
  return t;
}

struct Diff {
  double coloured_within = 0;  // fraction of pixels fully covered in both whose RGB differ by <= 3
  int max_alpha = 0;           // largest alpha difference (64 = one of 4 samples)
  double alpha_exact = 0;      // fraction of pixels with equal alpha
};

Diff compare(const Image& a, const Image& b) {
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  size_t full = 0, close = 0, same_alpha = 0, n = size_t(a.width) * a.height;
  Diff d;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t *p = &a.rgba[4 * i], *q = &b.rgba[4 * i];
    d.max_alpha = std::max(d.max_alpha, std::abs(int(p[3]) - int(q[3])));
    same_alpha += p[3] == q[3];
    if (p[3] == 255 && q[3] == 255) {
      ++full;
      close += std::abs(p[0] - q[0]) <= 3 && std::abs(p[1] - q[1]) <= 3 && std::abs(p[2] - q[2]) <= 3;
    }
  }
  d.coloured_within = full ? double(close) / double(full) : 0;
  d.alpha_exact = double(same_alpha) / double(n);
  return d;
}

}  // namespace

TEST_CASE("renderer matches the CPU reference rasteriser", "[render]") {
  auto& ctx = nvs::test::context();
  RenderOptions opt;
  opt.size = 48;
  Renderer gpu(ctx, opt);
  REQUIRE(gpu.samples() == 4);

  Mesh scene = sphere({-0.15f, 0.0f, 0.05f}, 0.3f, 12, 16, {0.9f, 0.4f, 0.2f});
  Mesh textured = sphere({0.2f, 0.1f, -0.1f}, 0.25f, 10, 14, {1.0f, 1.0f, 1.0f});
  textured.textures.push_back(checker(16, 4));
  textured.submeshes[0].texture = 0;
  append(scene, textured);  // overlapping: depth decides per sample

  auto all = view_set(24);
  std::vector<View> views = {all[0], all[4], all[9], all[15], all[22], all[23]};  // equator, +-30, +60, both poles
  auto got = gpu.render(scene, views);
  auto want = render_reference(scene, views, opt);
  REQUIRE(got.size() == views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    Diff d = compare(got[v], want[v]);
    INFO("view " << v << ": " << 100 * d.coloured_within << "% of covered pixels within 3/255, alpha equal on " << 100 * d.alpha_exact
                 << "%, largest alpha difference " << d.max_alpha);
    CHECK(d.coloured_within >= 0.98);
    CHECK(d.alpha_exact >= 0.98);
    CHECK(d.max_alpha <= 64);
  }
}

TEST_CASE("renderer lights the side facing the camera and keeps alpha as coverage", "[render]") {
  auto& ctx = nvs::test::context();
  RenderOptions opt;
  opt.size = 32;
  Renderer gpu(ctx, opt);
  Mesh white = sphere({0, 0, 0}, 0.4f, 16, 24, {1, 1, 1});
  auto im = gpu.render(white, view_set(11).subspan(0, 1))[0];
  // Facing the camera: ambient 0.5 + diffuse 0.3 (+ specular, which falls off within a pixel of
  // the centre at shininess 64); a normal facing away would give ambient only, 0.5.
  const uint8_t* centre = im.pixel(16, 16);
  CHECK(int(centre[0]) >= 204);
  CHECK(int(centre[3]) == 255);
  CHECK(int(im.pixel(0, 0)[3]) == 0);  // background
  // Rendering the same mesh twice gives the same bytes.
  CHECK(gpu.render(white, view_set(11).subspan(0, 1))[0].rgba == im.rgba);
}

TEST_CASE("view table: 24 views, the first 11 without diametric opposites, nearest view", "[render]") {
  auto v24 = view_set(24);
  REQUIRE(v24.size() == 24);
  REQUIRE(view_set(11).size() == 11);
  REQUIRE_THROWS_WITH(view_set(12), Catch::Contains("11 or 24"));
  for (size_t i = 0; i < 11; ++i)
    for (size_t j = 0; j < 11; ++j)
      CHECK(glm::dot(camera_position(v24[i], 1), camera_position(v24[j], 1)) > -0.999f);  // no opposite pair among the 11
  for (size_t i = 0; i < 24; ++i) {
    CHECK(nearest_view(camera_position(v24[i], 2.5f), v24) == int(i));
    glm::vec3 up = camera_up(v24[i]);
    CHECK(std::fabs(glm::dot(up, camera_position(v24[i], 1))) < 1e-5f);  // up is in the image plane, also at the poles
  }
}

TEST_CASE("camera: world +y is up in every image, +x on the right from azimuth 0, -z on the right from azimuth 90", "[render]") {
  auto& ctx = nvs::test::context();
  RenderOptions opt;
  opt.size = 64;
  Renderer gpu(ctx, opt);
  Mesh scene = sphere({0.3f, 0.0f, 0.0f}, 0.12f, 8, 12, {1, 0, 0});   // red at +x
  append(scene, sphere({0.0f, 0.3f, 0.0f}, 0.12f, 8, 12, {0, 1, 0}));  // green at +y
  append(scene, sphere({0.0f, 0.0f, 0.3f}, 0.12f, 8, 12, {0, 0, 1}));  // blue at +z
  // Centroid (x right, y down, in pixels from the centre) of the pixels where one channel leads.
  auto centroid = [](const Image& im, int channel) {
    double sx = 0, sy = 0, n = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const uint8_t* p = im.pixel(x, y);
        if (p[3] < 128 || p[channel] < 60 || p[channel] < 2 * std::max(p[(channel + 1) % 3], p[(channel + 2) % 3])) continue;
        sx += x + 0.5 - im.width / 2.0, sy += y + 0.5 - im.height / 2.0, ++n;
      }
    REQUIRE(n > 0);
    return glm::vec2(float(sx / n), float(sy / n));
  };
  std::vector<View> views = {{0, 0}, {90, 0}};
  auto im = gpu.render(scene, views);
  // From azimuth 0 the camera is on +z looking at the origin.
  CHECK(centroid(im[0], 0).x > 5);   // +x right
  CHECK(centroid(im[0], 1).y < -5);  // +y up (rows run down)
  // From azimuth 90 it is on +x: +z is on the left, world up still up.
  CHECK(centroid(im[1], 2).x < -5);
  CHECK(centroid(im[1], 1).y < -5);
  // And the pole views look down (elevation 90) or up at the object, +y towards the camera:
  // green, nearest, hides the centre from above.
  auto top = gpu.render(scene, view_set(24).subspan(22, 1))[0];
  const uint8_t* c = top.pixel(32, 32);
  CHECK(int(c[1]) > 2 * std::max(int(c[0]), int(c[2])));
}
