// Displays, rifles, speakers and telephones. Units: about 1 across, y up, the front (screen,
// drivers, keys; a rifle's muzzle) towards +z.
#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "shape_categories.hpp"
#include "shape_parts.hpp"

namespace nvs::data {

namespace {

using glm::vec2;
using glm::vec3;
using namespace parts;

glm::mat4 place(vec3 origin, float tilt_back = 0) {  // a frame at `origin`, its +y leaning back (towards -z)
  return glm::rotate(glm::translate(glm::mat4(1.0f), origin), -tilt_back, vec3(1, 0, 0));
}

// A disc whose axis runs along z, from z0 to z1, centred at (x, y).
Mesh disc_z(float x, float y, float z0, float z1, float radius, int segments = 16) {
  return cylinder({x, y, z0}, {x, y, z1}, radius, segments);
}

int screen_material(ShapeBuilder& b) {
  // Screens are mostly off (dark glass), sometimes showing a picture (a procedural texture).
  if (b.rng.chance(0.3)) return b.detail("screen", Finish::vivid, 1.0);
  return b.detail("screen", b.color(Finish::glass));
}

Finish device_finish(ShapeRng& r) {
  int k = r.pick(4);
  return k == 0 ? Finish::plastic : k == 1 ? Finish::metal : k == 2 ? Finish::dark : Finish::vivid;
}

}  // namespace

void build_display(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  double kind_roll = r.unit();
  enum { monitor, tv, crt, all_in_one } kind = kind_roll < 0.5 ? monitor : kind_roll < 0.75 ? tv : kind_roll < 0.87 ? crt : all_in_one;
  float aspect = kind == crt ? r.uniform(1.2f, 1.4f) : r.uniform(1.25f, 2.4f);
  float width = 1.0f, height = width / aspect, t = b.thick(kind == crt ? r.uniform(0.04f, 0.08f) : r.uniform(0.02f, 0.06f));
  float chin = kind == all_in_one ? r.uniform(0.04f, 0.12f) : r.chance(0.3) ? r.uniform(0.02f, 0.06f) : 0.0f;
  float lift = kind == monitor ? r.uniform(0.08f, 0.3f) : kind == tv ? r.uniform(0.03f, 0.12f) : kind == crt ? 0.0f : 0.005f;
  float tilt = kind == crt ? 0.0f : kind == tv ? r.uniform(0.0f, 0.03f) : r.uniform(0.0f, 0.15f);
  Finish finish = r.chance(0.7) ? (r.chance(0.6) ? Finish::dark : Finish::metal) : device_finish(r);
  int body = b.material("body", finish, 0.05);
  int screen = screen_material(b);
  float full_h = height + chin, bezel = r.uniform(0.012f, 0.06f), corner = r.uniform(0.0f, 0.03f);

  // The panel, in a frame at its bottom edge centre (leaning back by `tilt`); the screen on its front.
  glm::mat4 panel = place({0, lift, 0}, tilt);
  b.add(body, transformed(prism(rounded_rect({-width / 2, 0}, {width / 2, full_h}, corner), -t / 2, t / 2), panel));
  b.add(screen, transformed(prism(rounded_rect({-width / 2 + bezel, chin + bezel}, {width / 2 - bezel, full_h - bezel}, corner * 0.5f), t / 2 - 0.003f, t / 2 + 0.004f), panel));
  if (r.chance(0.5)) {  // a power light on the bezel
    int led = b.detail("led", r.chance(0.5) ? vec3(0.1f, 0.9f, 0.2f) : vec3(0.2f, 0.4f, 1.0f));
    b.add(led, transformed(box({width / 2 - bezel - 0.03f, chin + bezel * 0.3f, t / 2 - 0.002f}, {width / 2 - bezel - 0.015f, chin + bezel * 0.7f, t / 2 + 0.004f}), panel));
  }
  if (kind == crt) {  // the tube's housing tapers back from the face
    float back = width * r.uniform(0.5f, 0.85f), shrink = r.uniform(0.45f, 0.7f);
    auto rect = [&](float z, float s) {
      float hw = width / 2 * s, y0 = full_h / 2 * (1 - s), y1 = full_h / 2 * (1 + s);
      return std::vector<vec3>{{-hw, y0, z}, {hw, y0, z}, {hw, y1, z}, {-hw, y1, z}};
    };
    b.add(body, loft({rect(-t / 2 + 0.005f, 0.95f), rect(-t / 2 - back, shrink)}, false));
    if (r.chance(0.5)) b.add(body, box({-width * 0.3f, -b.thick(0.03f), -back * 0.6f}, {width * 0.3f, 0.005f, 0}));
  } else if (r.chance(0.6)) {  // a housing bump at the back
    float bw = width * r.uniform(0.25f, 0.6f), bh = height * r.uniform(0.25f, 0.6f), bt = b.thick(r.uniform(0.02f, 0.05f));
    b.add(body, transformed(box({-bw / 2, chin + height * 0.5f - bh / 2, -t / 2 - bt}, {bw / 2, chin + height * 0.5f + bh / 2, -t / 2 + 0.005f}), panel));
  }

  // What holds it up.
  float neck_w = b.thick(r.uniform(0.04f, 0.12f)), neck_d = b.thick(r.uniform(0.02f, 0.05f)), foot_t = b.thick(r.uniform(0.015f, 0.03f));
  vec3 back_mid = vec3(panel * glm::vec4(0, chin + height * 0.45f, -t / 2, 1));
  if (kind == monitor || (kind == tv && r.chance(0.5))) {  // a neck on a foot
    float fw = width * r.uniform(0.25f, 0.6f), fd = r.uniform(0.15f, 0.3f), fz = back_mid.z - neck_d / 2 - fd * 0.15f;
    if (r.chance(0.4)) b.add(body, transformed(cylinder({0, 0, 0}, {0, foot_t, 0}, 1.0f, 24), glm::translate(glm::mat4(1.0f), {0, 0, fz}) * glm::scale(glm::mat4(1.0f), {fw / 2, 1, fd / 2})));
    else b.add(body, slab(rounded_rect({-fw / 2, fz - fd / 2}, {fw / 2, fz + fd / 2}, 0.03f), 0, foot_t));
    vec3 neck_top = back_mid + vec3(0, 0, -neck_d / 2 + 0.005f);
    if (r.chance(0.4)) b.add(body, cylinder({0, foot_t - 0.005f, neck_top.z}, neck_top, b.radius(neck_w / 2), 14));
    else b.add(body, beam({0, foot_t - 0.005f, neck_top.z}, neck_top, neck_w, neck_d));
  } else if (kind == tv) {  // two feet near the ends
    float x = width * r.uniform(0.3f, 0.45f), reach = r.uniform(0.08f, 0.15f);
    for (float sx : {-1.0f, 1.0f}) {
      b.add(body, box({sx * x - neck_w / 2, 0, -reach}, {sx * x + neck_w / 2, foot_t, reach}));
      float post_top = std::max(lift + 0.02f, foot_t - 0.005f + b.min_thickness());
      float post_w = b.thick(neck_w / 2 + 0.02f);
      b.add(body, box({sx * x - post_w / 2, foot_t - 0.005f, -neck_d / 2}, {sx * x + post_w / 2, post_top, neck_d / 2}));
    }
  } else if (kind == all_in_one) {  // an easel leg behind
    float reach = r.uniform(0.15f, 0.3f);
    b.add(body, beam(back_mid + vec3(0, 0, 0.005f), {0, 0, back_mid.z - reach}, b.thick(width * r.uniform(0.1f, 0.3f)), neck_d));
  }
}

void build_speaker(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  double kind_roll = r.unit();
  enum { cabinet, soundbar, column, subwoofer } kind = kind_roll < 0.6 ? cabinet : kind_roll < 0.72 ? soundbar : kind_roll < 0.87 ? column : subwoofer;
  int k = r.pick(4);
  Finish finish = k == 0 ? Finish::wood : k == 1 ? Finish::dark : k == 2 ? Finish::plastic : Finish::vivid;
  int body = b.material("cabinet", finish, finish == Finish::wood ? 0.6 : 0.1);
  int surround = b.detail("surrounds", b.color(Finish::dark));
  int cones = b.detail("cones", r.chance(0.6) ? b.color(Finish::dark) : b.color(r.chance(0.5) ? Finish::metal : Finish::vivid));

  // A driver on a front face at z: rubber surround, a cone bulging out, a dust cap.
  auto driver = [&](float x, float y, float z, float radius) {
    b.add(surround, disc_z(x, y, z - 0.004f, z + 0.006f, radius, 18));
    b.add(cones, frustum({x, y, z + 0.004f}, {x, y, z + 0.008f + radius * 0.15f}, radius * 0.85f, radius * 0.35f, 18));
    b.add(cones, ellipsoid({x, y, z + 0.008f + radius * 0.15f}, {radius * 0.3f, radius * 0.3f, radius * 0.12f}, 12, 6));
  };
  auto grille = [&](vec2 lo, vec2 hi, float z) {
    int cloth = b.detail("grille", Finish::fabric, 0.5);
    b.add(cloth, prism(rounded_rect(lo, hi, 0.01f), z - 0.004f, z + 0.008f));
  };

  float y0 = 0;  // the cabinet's bottom: above feet or a stand
  if (kind == cabinet || kind == subwoofer) {
    float width = kind == subwoofer ? r.uniform(0.35f, 0.6f) : r.uniform(0.22f, 0.6f);
    float height = kind == subwoofer ? width * r.uniform(0.85f, 1.2f) : r.uniform(0.3f, 1.1f);
    float depth = kind == subwoofer ? width * r.uniform(0.85f, 1.2f) : r.uniform(0.2f, 0.5f);
    double base_roll = r.unit();
    if (base_roll < 0.35) {  // feet: spikes or pucks
      float foot_h = b.thick(r.uniform(0.02f, 0.05f)), foot_r = b.radius(r.uniform(0.015f, 0.03f));
      bool spikes = r.chance(0.5);
      for (float sx : {-1.0f, 1.0f})
        for (float sz : {-1.0f, 1.0f}) {
          vec3 at(sx * (width / 2 - foot_r * 1.5f), 0, sz * (depth / 2 - foot_r * 1.5f));
          b.add(body, frustum(at, at + vec3(0, foot_h + 0.01f, 0), spikes ? 0.0f : foot_r, spikes ? foot_r * 1.3f : foot_r, 10));
        }
      y0 = foot_h;
    } else if (base_roll < 0.5 && height < 0.55f) {  // a stand: a pole on a plate
      int stand = b.material("stand", Finish::metal);
      float pole = r.uniform(0.4f, 0.8f), plate = b.thick(r.uniform(0.015f, 0.03f));
      b.add(stand, box({-width * 0.6f, 0, -depth * 0.6f}, {width * 0.6f, plate, depth * 0.6f}));
      b.add(stand, cylinder({0, plate - 0.005f, 0}, {0, plate + pole, 0}, b.radius(r.uniform(0.02f, 0.04f)), 12));
      b.add(stand, box({-width * 0.45f, plate + pole - 0.005f, -depth * 0.45f}, {width * 0.45f, plate + pole + plate, depth * 0.45f}));
      y0 = plate * 2 + pole;
    }
    float corner = r.chance(0.5) ? r.uniform(0.01f, 0.06f) : 0.0f;
    b.add(body, slab(rounded_rect({-width / 2, -depth / 2}, {width / 2, depth / 2}, corner), y0, y0 + height));
    float front = depth / 2, margin = r.uniform(0.03f, 0.08f) * width;
    if (r.chance(kind == subwoofer ? 0.1 : 0.2)) {
      grille({-width / 2 + 0.01f, y0 + 0.01f}, {width / 2 - 0.01f, y0 + height - 0.01f}, front);
      return;
    }
    if (kind == subwoofer) {
      driver(0, y0 + height / 2, front, std::min(width, height) * r.uniform(0.3f, 0.42f));
      return;
    }
    // Top to bottom: a tweeter, perhaps a midrange, then the woofers; a port under them.
    float tweeter = std::min(width * 0.2f, r.uniform(0.025f, 0.05f)), woofer = std::min(width * 0.42f, r.uniform(0.06f, 0.18f));
    float y = y0 + height - margin - tweeter;
    driver(0, y, front, tweeter);
    y -= tweeter + margin * 0.6f;
    bool twin = width > 0.45f && r.chance(0.3);
    int woofers = r.range(1, 3);
    float w = twin ? std::min(woofer, width * 0.22f) : woofer;
    for (int i = 0; i < woofers && y - 2 * w > y0 + margin * 0.5f; ++i) {
      y -= w;
      if (twin) {
        driver(-width * 0.24f, y, front, w);
        driver(width * 0.24f, y, front, w);
      } else {
        driver(0, y, front, w);
      }
      y -= w + margin * 0.5f;
    }
    if (r.chance(0.4) && y - 0.05f > y0 + margin * 0.5f) {
      int port = b.detail("port", vec3(0.01f));
      b.add(port, disc_z(0, std::max(y0 + margin + 0.02f, y - 0.04f), front - 0.004f, front + 0.003f, std::min(0.035f, width * 0.12f), 14));
    }
  } else if (kind == soundbar) {
    float height = b.thick(r.uniform(0.07f, 0.15f)), depth = b.thick(r.uniform(0.07f, 0.15f)), feet = b.thick(0.015f);
    for (float sx : {-0.4f, 0.4f}) b.add(body, box({sx - 0.04f, 0, -b.thick(depth * 0.6f) / 2}, {sx + 0.04f, feet + 0.005f, b.thick(depth * 0.6f) / 2}));
    b.add(body, slab(rounded_rect({-0.5f, -depth / 2}, {0.5f, depth / 2}, std::min(depth * 0.4f, 0.03f)), feet, feet + height));
    if (r.chance(0.6)) {
      grille({-0.48f, feet + 0.01f}, {0.48f, feet + height - 0.01f}, depth / 2);
    } else {
      int count = r.range(2, 6);
      float radius = std::min(height * 0.38f, 0.9f / float(count) * 0.4f);
      for (int i = 0; i < count; ++i) driver(-0.45f + 0.9f * (float(i) + 0.5f) / float(count), feet + height / 2, depth / 2, radius);
    }
  } else {  // a column: a round body in cloth, a cap, a ring of light
    float radius = r.uniform(0.12f, 0.3f), height = r.uniform(0.25f, 1.0f), base = b.thick(r.uniform(0.015f, 0.04f));
    int cloth = b.material("cloth", Finish::fabric, 0.5);
    b.add(body, frustum({0, 0, 0}, {0, base, 0}, radius * 0.9f, radius, 28));
    b.add(cloth, cylinder({0, base - 0.005f, 0}, {0, base + height, 0}, radius, 28));
    float cap = b.thick(r.uniform(0.01f, 0.04f));
    b.add(body, lathe({0, base + height - 0.005f, 0}, {{radius, 0}, {radius * 0.9f, cap}, {0, cap * 1.2f}}, 28));
    int ring = b.detail("light", r.chance(0.5) ? vec3(0.2f, 0.6f, 1.0f) : vec3(0.9f, 0.9f, 1.0f));
    b.add(ring, cylinder({0, base + height + cap * 0.9f, 0}, {0, base + height + cap * 1.2f + 0.004f, 0}, radius * 0.3f, 20));
  }
}

void build_telephone(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  double kind_roll = r.unit();
  enum { smartphone, keypad, flip, desk } kind = kind_roll < 0.45 ? smartphone : kind_roll < 0.65 ? keypad : kind_roll < 0.75 ? flip : desk;
  int body = b.material("body", device_finish(r), 0.1);
  int screen = screen_material(b);
  int keys = b.detail("keys", r.chance(0.5) ? Finish::light : Finish::plastic);

  // A grid of keys on a face in `frame` coordinates (the face at z = 0, keys standing out to +z).
  auto keypad_grid = [&](const glm::mat4& frame, vec2 lo, vec2 hi, int cols, int rows) {
    vec2 cell = (hi - lo) / vec2(float(cols), float(rows));
    for (int i = 0; i < cols; ++i)
      for (int j = 0; j < rows; ++j) {
        vec2 a = lo + cell * vec2(float(i), float(j)) + cell * 0.15f, c = lo + cell * vec2(float(i + 1), float(j + 1)) - cell * 0.15f;
        b.add(keys, transformed(box({a.x, a.y, -0.003f}, {c.x, c.y, 0.008f}), frame));
      }
  };

  if (kind == smartphone || kind == keypad) {
    float width = kind == smartphone ? r.uniform(0.42f, 0.6f) : r.uniform(0.33f, 0.5f), height = 1.0f;
    float depth = b.thick(kind == smartphone ? r.uniform(0.04f, 0.09f) : r.uniform(0.07f, 0.14f));
    float corner = r.uniform(0.03f, 0.1f);
    b.add(body, prism(rounded_rect({-width / 2, 0}, {width / 2, height}, corner), -depth / 2, depth / 2));
    glm::mat4 face = glm::translate(glm::mat4(1.0f), {0, 0, depth / 2});
    float side = r.uniform(0.015f, 0.04f);
    if (kind == smartphone) {
      float bottom = r.uniform(0.02f, 0.12f), top = r.uniform(0.02f, 0.12f);
      b.add(screen, prism(rounded_rect({-width / 2 + side, bottom}, {width / 2 - side, height - top}, corner * 0.6f), depth / 2 - 0.003f, depth / 2 + 0.004f));
      if (bottom > 0.07f && r.chance(0.5)) b.add(keys, disc_z(0, bottom / 2, depth / 2 - 0.003f, depth / 2 + 0.004f, bottom * 0.3f, 14));
    } else {
      b.add(screen, prism(rounded_rect({-width / 2 + side * 1.5f, height * 0.55f}, {width / 2 - side * 1.5f, height * 0.9f}, 0.01f), depth / 2 - 0.003f, depth / 2 + 0.004f));
      b.add(keys, disc_z(0, height * 0.48f, depth / 2 - 0.003f, depth / 2 + 0.008f, width * 0.12f, 14));
      keypad_grid(face, {-width / 2 + side * 1.5f, height * 0.05f}, {width / 2 - side * 1.5f, height * 0.42f}, 3, r.range(4, 5));
      if (r.chance(0.35)) b.add(body, cylinder({width * 0.3f, height - 0.05f, -depth * 0.1f}, {width * 0.3f, height + r.uniform(0.08f, 0.2f), -depth * 0.1f}, b.radius(0.02f), 10));
    }
    int camera = b.detail("camera", b.color(Finish::dark));
    int lenses = r.range(1, 3);
    for (int i = 0; i < lenses; ++i) b.add(camera, disc_z(-width / 2 + 0.09f, height - 0.09f - 0.08f * float(i), -depth / 2 - 0.006f, -depth / 2 + 0.003f, 0.03f, 14));
    b.add(keys, box({width / 2 - 0.004f, height * 0.6f, -depth * 0.2f}, {width / 2 + 0.006f, height * 0.75f, depth * 0.2f}));
  } else if (kind == flip) {  // two halves on a hinge, the top one leaning back
    float width = r.uniform(0.33f, 0.5f), lower = r.uniform(0.45f, 0.55f), upper = r.uniform(0.42f, 0.55f);
    float depth = b.thick(r.uniform(0.045f, 0.08f)), open = r.uniform(0.15f, 0.55f);
    b.add(body, prism(rounded_rect({-width / 2, 0}, {width / 2, lower}, 0.04f), -depth / 2, depth / 2));
    b.add(body, cylinder({-width * 0.45f, lower, -depth * 0.1f}, {width * 0.45f, lower, -depth * 0.1f}, depth * 0.55f, 14));
    glm::mat4 top = place({0, lower, -depth * 0.1f}, open);
    b.add(body, transformed(prism(rounded_rect({-width / 2, 0}, {width / 2, upper}, 0.04f), -depth / 2 + depth * 0.1f, depth / 2 + depth * 0.1f), top));
    b.add(screen, transformed(prism(rounded_rect({-width / 2 + 0.03f, upper * 0.15f}, {width / 2 - 0.03f, upper * 0.9f}, 0.01f), depth * 0.6f - 0.003f, depth * 0.6f + 0.004f), top));
    keypad_grid(glm::translate(glm::mat4(1.0f), {0, 0, depth / 2}), {-width / 2 + 0.04f, 0.05f}, {width / 2 - 0.04f, lower * 0.75f}, 3, 4);
  } else {  // a desk phone: a wedge base, a handset lying across its back, keys on the slope
    float width = r.uniform(0.5f, 0.9f), depth = r.uniform(0.45f, 0.8f), back_h = r.uniform(0.12f, 0.25f), front_h = back_h * r.uniform(0.3f, 0.7f);
    b.add(body, side_prism({{-depth / 2, 0}, {depth / 2, 0}, {depth / 2, front_h}, {-depth / 2, back_h}}, -width / 2, width / 2));
    float slope = std::atan2(back_h - front_h, depth);
    auto on_slope = [&](float x, float z) {  // a frame on the top face, z along it towards the front
      float y = back_h + (front_h - back_h) * (z + depth / 2) / depth;
      return glm::rotate(glm::translate(glm::mat4(1.0f), {x, y, z}), slope, vec3(1, 0, 0)) * glm::rotate(glm::mat4(1.0f), -kPi / 2, vec3(1, 0, 0));
    };
    int handset = r.chance(0.6) ? body : b.material("handset", device_finish(r), 0.1);
    float len = width * r.uniform(0.8f, 1.0f), grip = b.thick(r.uniform(0.05f, 0.08f)), end = r.uniform(0.12f, 0.18f);
    glm::mat4 rest = on_slope(0, -depth / 2 + end * 0.7f + 0.02f);  // local: x across, y back along the slope, z up
    b.add(handset, transformed(box({-len / 2 + end * 0.5f, -grip / 2, 0}, {len / 2 - end * 0.5f, grip / 2, grip}), rest));
    bool round_ends = r.chance(0.5);
    for (float sx : {-1.0f, 1.0f}) {
      vec3 c(sx * (len / 2 - end / 2), 0, grip * 0.9f);
      if (round_ends) b.add(handset, transformed(ellipsoid(c, {end / 2, end * 0.6f, grip * 0.9f}, 14, 8), rest));
      else b.add(handset, transformed(box(c - vec3(end / 2, end * 0.55f, grip * 0.9f), c + vec3(end / 2, end * 0.55f, grip * 0.5f)), rest));
    }
    float pad_x = r.chance(0.5) ? width * 0.15f : -width * 0.15f;
    glm::mat4 pad = on_slope(pad_x, depth * 0.15f);  // local: x across, y back along the slope, z up
    keypad_grid(pad, {-width * 0.15f, -depth * 0.2f}, {width * 0.15f, depth * 0.15f}, 3, 4);
    if (r.chance(0.5)) b.add(screen, transformed(box({-2 * pad_x - width * 0.12f, -depth * 0.12f, -0.003f}, {-2 * pad_x + width * 0.12f, depth * 0.05f, 0.004f}), pad));
    if (r.chance(0.5)) {  // the coiled cord, as a bent rod from the handset down the side
      vec3 from = vec3(rest * glm::vec4(-len / 2, 0, grip * 0.5f, 1));
      float cord = b.radius(r.uniform(0.006f, 0.012f));
      b.add(handset, rod({from, {-width / 2 - cord * 3, from.y * 0.7f, from.z + 0.05f}, {-width / 2 - cord * 3, cord, from.z + 0.15f}, {-width / 2 + 0.03f, cord, from.z + 0.25f}}, cord, 8));
    }
  }
}

void build_rifle(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  int metal = b.material("metal", r.chance(0.7) ? b.color(Finish::dark) : b.color(Finish::metal));
  Finish stock_finish = r.chance(0.5) ? Finish::wood : r.chance(0.6) ? Finish::dark : Finish::plastic;
  int furniture = b.material("stock", stock_finish, stock_finish == Finish::wood ? 0.6 : 0.1);
  float width = b.thick(r.uniform(0.035f, 0.06f)), inner = b.thick(width * 0.9f);  // receiver; stock and grips
  float z0 = r.uniform(-0.22f, -0.08f), z1 = z0 + r.uniform(0.2f, 0.35f), high = b.thick(r.uniform(0.05f, 0.1f));
  b.add(metal, box({-width / 2, 0, z0}, {width / 2, high, z1}));

  float barrel_r = b.radius(r.uniform(0.01f, 0.022f)), barrel_y = high * 0.65f;
  // Carbines to long rifles: the barrel and the stock set the length.
  float muzzle = z1 + r.uniform(0.3f, 0.65f), butt_z = z0 - r.uniform(0.25f, 0.42f);
  b.add(metal, cylinder({0, barrel_y, z1 - 0.02f}, {0, barrel_y, muzzle}, barrel_r, 12));
  if (r.chance(0.4)) b.add(metal, cylinder({0, barrel_y, muzzle - b.thick(0.05f)}, {0, barrel_y, muzzle + 0.01f}, barrel_r * 1.4f, 12));
  float guard_end = z1;
  if (r.chance(0.7)) {  // a handguard around the barrel, round or square
    guard_end = std::min(muzzle - 0.08f, z1 + r.uniform(0.15f, 0.35f));
    float below = b.thick(high * 0.8f) * 0.55f, above = b.thick(high * 0.8f) * 0.45f;
    if (r.chance(0.5)) b.add(furniture, cylinder({0, barrel_y, z1 - 0.01f}, {0, barrel_y, guard_end}, b.radius(std::max(barrel_r * 1.6f, width * 0.5f)), 14));
    else b.add(furniture, box({-width * 0.5f, barrel_y - below, z1 - 0.01f}, {width * 0.5f, barrel_y + above, guard_end}));
  }
  b.add(metal, box({-b.thick(0.01f) / 2, barrel_y, muzzle - 0.03f - b.thick(0.015f)}, {b.thick(0.01f) / 2, barrel_y + b.thick(barrel_r + 0.03f), muzzle - 0.03f}));

  // The stock: a solid profile with a wrist, a skeleton of rods, or a stub; then a pistol grip.
  double stock_roll = r.unit();
  bool pistol_grip = r.chance(0.6);
  float drop = r.uniform(0.0f, 0.05f), butt = r.uniform(0.1f, 0.18f);
  if (stock_roll < 0.65) {
    float wrist = pistol_grip ? high * 0.15f : -r.uniform(0.01f, 0.04f);  // a wrist dips below the receiver
    b.add(furniture, side_prism({{z0 + 0.02f, high * 0.95f}, {butt_z, high * 0.95f - drop}, {butt_z, high * 0.95f - drop - butt}, {z0 - r.uniform(0.06f, 0.12f), wrist}, {z0 + 0.02f, high * 0.15f}}, -inner / 2, inner / 2));
  } else if (stock_roll < 0.85) {
    float rod_r = b.radius(0.012f);
    b.add(metal, rod({{0, high * 0.8f, z0 + 0.01f}, {0, high * 0.9f - drop, butt_z + 0.02f}, {0, high * 0.9f - drop - butt, butt_z + 0.02f}, {0, high * 0.2f, z0 + 0.01f}}, rod_r, 10));
    b.add(furniture, box({-width * 0.5f, high * 0.9f - drop - butt - 0.01f, butt_z}, {width * 0.5f, high * 0.9f - drop + 0.01f, butt_z + b.thick(0.02f)}));
  } else {
    pistol_grip = true;
    b.add(furniture, box({-inner / 2, 0, z0 - b.thick(r.uniform(0.05f, 0.12f))}, {inner / 2, high, z0 + 0.01f}));
  }
  if (pistol_grip) {
    float grip_len = b.thick(r.uniform(0.08f, 0.14f)), rake = r.uniform(0.15f, 0.5f);
    vec3 top(0, 0.01f, z0 + 0.05f), bottom = top + grip_len * vec3(0, -std::cos(rake), -std::sin(rake));
    b.add(furniture, beam(top, bottom, inner, b.thick(r.uniform(0.035f, 0.05f))));
  }
  int trigger = b.detail("trigger", b.color(Finish::dark));
  b.add(trigger, rod({{0, 0.005f, z0 + 0.07f}, {0, -0.03f, z0 + 0.08f}, {0, -0.03f, z0 + 0.13f}, {0, 0.005f, z0 + 0.14f}}, 0.004f, 6));
  b.add(trigger, box({-0.004f, -0.02f, z0 + 0.1f}, {0.004f, 0.005f, z0 + 0.106f}));

  if (r.chance(0.7)) {  // a magazine, straight or curved
    float len = b.thick(r.uniform(0.08f, 0.22f)), mag_d = b.thick(r.uniform(0.04f, 0.07f)), lean = r.uniform(-0.1f, 0.35f);
    vec3 top(0, 0.01f, std::min(z1 - mag_d, z0 + 0.14f + mag_d));
    if (r.chance(0.3)) {
      float half = b.thick(len * 0.5f);
      vec3 mid = top + half * vec3(0, -std::cos(lean), std::sin(lean));
      vec3 end = mid + half * vec3(0, -std::cos(lean + 0.4f), std::sin(lean + 0.4f));
      b.add(metal, beam(top, mid + vec3(0, -0.005f, 0), inner, mag_d));
      b.add(metal, beam(mid, end, inner, mag_d));
    } else {
      b.add(metal, beam(top, top + len * vec3(0, -std::cos(lean), std::sin(lean)), inner, mag_d));
    }
  }
  if (r.chance(0.45)) {  // a telescopic sight on two mounts
    float scope_r = b.radius(r.uniform(0.01f, 0.016f)), lift = b.thick(0.02f), y = high + lift + scope_r;
    float s0 = z0 + r.uniform(-0.05f, 0.03f), s1 = s0 + r.uniform(0.2f, 0.32f), bell = r.uniform(1.3f, 1.8f);
    b.add(metal, cylinder({0, y, s0 + 0.03f}, {0, y, s1 - 0.04f}, scope_r, 14));
    b.add(metal, frustum({0, y, s0}, {0, y, s0 + b.thick(0.05f)}, scope_r * bell * 0.9f, scope_r, 14));
    b.add(metal, frustum({0, y, s1 - b.thick(0.06f)}, {0, y, s1}, scope_r, scope_r * bell, 14));
    for (float z : {s0 + 0.07f, s1 - 0.08f}) b.add(metal, box({-inner / 2, high - 0.005f, z - b.thick(0.015f) / 2}, {inner / 2, y, z + b.thick(0.015f) / 2}));
  } else {
    b.add(metal, box({-inner / 2, high - 0.005f, z0 + 0.02f}, {inner / 2, high + b.thick(0.015f), z0 + 0.02f + b.thick(0.02f)}));
  }
  if (guard_end > z1 && r.chance(0.2)) {  // a bipod folded down
    float leg = b.radius(0.007f), spread = r.uniform(0.04f, 0.1f), reach = r.uniform(0.12f, 0.22f);
    vec3 pivot(0, barrel_y - high * 0.4f, guard_end - 0.03f);
    for (float sx : {-1.0f, 1.0f}) b.add(metal, cylinder(pivot, pivot + vec3(sx * spread, -reach, 0.04f), leg, 8));
  }
  if (r.chance(0.6)) {  // the bolt handle on the right
    int bolt = b.detail("bolt", b.color(Finish::metal));
    b.add(bolt, rod({{width / 2 - 0.005f, high * 0.7f, z0 + 0.05f}, {width / 2 + 0.03f, high * 0.5f, z0 + 0.05f}}, 0.006f, 6));
    b.add(bolt, ellipsoid({width / 2 + 0.03f, high * 0.5f, z0 + 0.05f}, vec3(0.01f), 8, 4));
  }
}

}  // namespace nvs::data
