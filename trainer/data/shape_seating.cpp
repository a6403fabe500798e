// Benches, chairs and sofas: a seat at some height, what holds it up, and optionally a back and
// arms. Units: about 1 across, y up, the sitter faces +z.
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "shape_categories.hpp"
#include "shape_parts.hpp"

namespace nvs::data {

namespace {

using glm::vec3;
using namespace parts;

// The frame of a backrest leaning back by `tilt` radians: x across, y up the back, z through it,
// with its origin at `bottom` (inside the seat, so the back joins it).
glm::mat4 back_frame(vec3 bottom, float tilt) {
  return glm::rotate(glm::translate(glm::mat4(1.0f), bottom), -tilt, vec3(1, 0, 0));
}

// Posts at both sides, then either a solid panel, vertical slats under a top rail, or horizontal
// rails: a backrest `width` wide and `height` tall in back_frame coordinates, `t` thick.
void add_back(ShapeBuilder& b, int mat, const glm::mat4& frame, float width, float height, float t) {
  ShapeRng& r = b.rng;
  int kind = r.pick(3);
  if (kind == 0) {
    float corner = r.chance(0.5) ? r.uniform(0.0f, 0.5f) * width : 0.0f;
    b.add(mat, transformed(prism(rounded_rect({-width / 2, 0}, {width / 2, height}, corner), -t / 2, t / 2), frame));
    return;
  }
  float post = b.thick(r.uniform(0.025f, 0.06f));
  for (float side : {-1.0f, 1.0f}) {
    float x = side * (width - post) / 2;
    b.add(mat, transformed(box({x - post / 2, 0, -t / 2}, {x + post / 2, height, t / 2}), frame));
  }
  float inner = width - 2 * post;
  if (kind == 1) {  // a top rail and vertical slats between it and the seat
    float rail = b.thick(r.uniform(0.04f, 0.12f));
    b.add(mat, transformed(box({-width / 2, height - rail, -t / 2}, {width / 2, height, t / 2}), frame));
    float slat = b.thick(r.uniform(0.02f, 0.06f));
    int count = std::min(r.range(1, 6), int(inner / (2 * slat)));
    for (int i = 0; i < count; ++i) {
      float x = -inner / 2 + inner * (float(i) + 0.5f) / float(count);
      float half_t = b.thick(t * 0.8f) / 2;  // a little inside the posts where they allow it
      b.add(mat, transformed(box({x - slat / 2, 0, -half_t}, {x + slat / 2, height - rail / 2, half_t}), frame));
    }
  } else {  // horizontal rails between the posts
    float rail = b.thick(r.uniform(0.03f, 0.09f));
    int count = std::max(1, std::min(r.range(1, 4), int(height / (2 * rail))));
    for (int i = 0; i < count; ++i) {
      float y = height - rail / 2 - float(i) * (height - rail) * 0.9f / float(std::max(1, count));
      b.add(mat, transformed(box({-width / 2 + post / 2, y - rail / 2, -t / 2}, {width / 2 - post / 2, y + rail / 2, t / 2}), frame));
    }
  }
}

// A leg from the floor to `top`, square or round, tapered or not; `foot` is where it stands.
void add_leg(ShapeBuilder& b, int mat, vec3 foot, vec3 top, float thickness, bool round, float taper) {
  if (round) b.add(mat, frustum(foot, top, b.radius(thickness * taper / 2), thickness / 2, 12));
  else b.add(mat, beam(foot, top, thickness, thickness));
}

Finish frame_finish(ShapeRng& r) {
  int k = r.pick(3);
  return k == 0 ? Finish::wood : k == 1 ? Finish::metal : Finish::plastic;
}

}  // namespace

void build_chair(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  float width = r.uniform(0.38f, 0.62f), depth = r.uniform(0.36f, 0.6f), seat_y = r.uniform(0.32f, 0.55f);
  float seat_t = b.thick(r.uniform(0.03f, 0.09f)), seat_bottom = seat_y - seat_t;
  double base_roll = r.unit();
  enum { legs, pedestal, sled, panels } base = base_roll < 0.55 ? legs : base_roll < 0.75 ? pedestal : base_roll < 0.87 ? sled : panels;
  Finish finish = frame_finish(r);
  int frame = b.material("frame", finish, finish == Finish::wood ? 0.5 : 0.1);
  int seat = frame;
  if (r.chance(0.5)) {
    int k = r.pick(3);
    seat = b.material("seat", k == 0 ? Finish::fabric : k == 1 ? Finish::plastic : Finish::wood, 0.45);
  }

  bool round_seat = base != panels && r.chance(0.15);
  if (round_seat) {
    b.add(seat, transformed(cylinder({0, seat_bottom, 0}, {0, seat_y, 0}, width / 2, 20), glm::scale(glm::mat4(1.0f), {1, 1, depth / width})));
  } else {
    float corner = r.chance(0.5) ? r.uniform(0.0f, 0.1f) : 0.0f;
    b.add(seat, slab(rounded_rect({-width / 2, -depth / 2}, {width / 2, depth / 2}, corner), seat_bottom, seat_y));
  }
  if (r.chance(0.25)) {  // a cushion on the seat
    int cushion = b.material("cushion", Finish::fabric, 0.4);
    float inset = r.uniform(0.01f, 0.04f), t = b.thick(r.uniform(0.03f, 0.07f));
    b.add(cushion, slab(rounded_rect({-width / 2 + inset, -depth / 2 + inset}, {width / 2 - inset, depth / 2 - inset}, 0.03f), seat_y - 0.01f, seat_y + t));
  }

  float leg_t = b.thick(r.uniform(0.025f, 0.06f));
  float half_w = round_seat ? width * 0.33f : width / 2, half_d = round_seat ? depth * 0.33f : depth / 2;
  float panel_t = b.thick(r.uniform(0.03f, 0.07f));
  float arm_h = r.uniform(0.14f, 0.27f);
  bool panel_arms = false;
  if (base == legs) {
    bool round = r.chance(0.4);
    float splay = r.chance(0.4) ? r.uniform(0.01f, 0.06f) : 0.0f, inset = r.uniform(0.0f, 0.04f);
    float taper = r.chance(0.3) ? r.uniform(0.6f, 0.9f) : 1.0f;
    vec3 foot[4], top[4];
    for (int i = 0; i < 4; ++i) {
      float sx = (i & 1) ? 1.0f : -1.0f, sz = (i & 2) ? 1.0f : -1.0f;
      top[i] = {sx * (half_w - inset - leg_t / 2), seat_bottom + seat_t / 2, sz * (half_d - inset - leg_t / 2)};
      foot[i] = {top[i].x + sx * splay, 0, top[i].z + sz * splay};
      add_leg(b, frame, foot[i], top[i], leg_t, round, taper);
    }
    if (r.chance(0.35)) {  // stretchers between the legs: around all four sides, or an H
      float h = r.uniform(0.12f, 0.4f) * seat_bottom, s = b.thick(leg_t * 0.7f);
      auto at = [&](int i) { return foot[i] + (top[i] - foot[i]) * (h / top[i].y); };
      bool h_pattern = r.chance(0.5);
      b.add(frame, beam(at(0), at(2), s, s));  // left side, back to front
      b.add(frame, beam(at(1), at(3), s, s));
      if (h_pattern) {
        b.add(frame, beam(0.5f * (at(0) + at(2)), 0.5f * (at(1) + at(3)), s, s));
      } else {
        b.add(frame, beam(at(0), at(1), s, s));
        b.add(frame, beam(at(2), at(3), s, s));
      }
    }
  } else if (base == pedestal) {
    float column = b.radius(r.uniform(0.02f, 0.045f)), foot_y = b.thick(r.uniform(0.03f, 0.06f));
    b.add(frame, cylinder({0, foot_y * 0.5f, 0}, {0, seat_bottom + 0.01f, 0}, column, 14));
    float mech = b.thick(r.uniform(0.03f, 0.06f));
    b.add(frame, box({-width * 0.25f, seat_bottom - mech, -depth * 0.25f}, {width * 0.25f, seat_bottom + 0.01f, depth * 0.25f}));
    if (r.chance(0.7)) {  // a star of spokes, with casters or glides
      int spokes = r.range(4, 5);
      float reach = r.uniform(0.22f, 0.32f), spoke = b.thick(r.uniform(0.03f, 0.05f));
      bool casters = r.chance(0.7);
      float caster = b.radius(r.uniform(0.02f, 0.03f)), lift = casters ? 2 * caster : 0.0f;
      for (int i = 0; i < spokes; ++i) {
        float a = 6.2831853f * float(i) / float(spokes) + 0.3f;
        vec3 end(reach * std::sin(a), lift, reach * std::cos(a));
        b.add(frame, beam({0, lift + foot_y * 0.5f, 0}, end + vec3(0, spoke * 0.5f, 0), spoke, spoke));
        if (casters) b.add(frame, ellipsoid(end + vec3(0, caster, 0), vec3(caster), 10, 6));
      }
    } else {
      float radius = r.uniform(0.18f, 0.28f);
      b.add(frame, frustum({0, 0, 0}, {0, foot_y, 0}, radius, radius * r.uniform(0.5f, 0.95f), 20));
    }
  } else if (base == sled) {  // a rod loop each side: floor rail, front and back uprights
    float rod_r = b.radius(r.uniform(0.012f, 0.025f));
    for (float side : {-1.0f, 1.0f}) {
      float x = side * (width / 2 - rod_r);
      b.add(frame, rod({{x, seat_bottom + 0.01f, depth / 2 - 0.05f}, {x, rod_r, depth / 2}, {x, rod_r, -depth / 2}, {x, seat_bottom + 0.01f, -depth / 2 + 0.05f}}, rod_r));
    }
  } else {  // solid side panels, perhaps rising into arms
    panel_arms = r.chance(0.5);
    float top = panel_arms ? seat_y + arm_h : seat_y;
    for (float side : {-1.0f, 1.0f}) {
      float x0 = side < 0 ? -width / 2 - panel_t : width / 2, x1 = x0 + panel_t;
      b.add(frame, box({x0, 0, -depth / 2}, {x1, top, depth / 2}));
    }
  }

  bool has_back = r.chance(0.96);  // the rest are stools
  if (has_back) {
    float height = r.uniform(0.15f, 0.65f), tilt = r.uniform(0.0f, 0.3f), t = b.thick(r.uniform(0.025f, 0.07f));
    float back_w = round_seat ? width * 0.8f : width * r.uniform(0.75f, 1.0f);
    float z = round_seat ? -depth * 0.4f : -depth / 2 + t / 2;
    int back = r.chance(0.7) ? seat : frame;
    add_back(b, back, back_frame({0, seat_y - seat_t * 0.5f, z}, tilt), back_w, height + seat_t * 0.5f, t);
  }
  if (has_back && !panel_arms && !round_seat && r.chance(0.3)) {  // armrests: a post and a pad each side
    float pad_w = b.thick(r.uniform(0.04f, 0.08f)), pad_t = b.thick(r.uniform(0.025f, 0.05f)), post = b.thick(r.uniform(0.025f, 0.05f));
    float overhang = r.uniform(0.0f, 0.04f);
    for (float side : {-1.0f, 1.0f}) {
      float x = side * (width / 2 - pad_w / 2 + overhang);
      b.add(frame, box({x - post / 2, seat_bottom, depth / 2 - 0.06f - post}, {x + post / 2, seat_y + arm_h, depth / 2 - 0.06f}));
      b.add(seat, box({x - pad_w / 2, seat_y + arm_h - pad_t, -depth / 2}, {x + pad_w / 2, seat_y + arm_h, depth / 2 - 0.03f}));
    }
  }
}

void build_sofa(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  float width = r.uniform(0.9f, 1.7f), depth = r.uniform(0.45f, 0.8f);
  float leg_h = r.chance(0.65) ? b.thick(r.uniform(0.03f, 0.12f)) : 0.0f;
  float seat_y = leg_h + r.uniform(0.22f, 0.32f), cushion_t = b.thick(r.uniform(0.06f, 0.12f));
  float back_h = r.uniform(0.15f, 0.45f), back_t = b.thick(r.uniform(0.1f, 0.25f));
  int upholstery = b.material("upholstery", Finish::fabric, 0.5);
  int cushions = r.chance(0.3) ? b.material("cushions", Finish::fabric, 0.5) : upholstery;

  double arms_roll = r.unit();
  bool left_arm = arms_roll < 0.85, right_arm = arms_roll < 0.7;
  bool chaise = !right_arm && r.chance(0.6);
  float arm_w = b.thick(r.uniform(0.07f, 0.2f)), arm_h = r.uniform(0.04f, back_h), arm_front = r.uniform(0.0f, 0.08f);
  bool round_arms = r.chance(0.4);
  float inner_l = -width / 2 + (left_arm ? arm_w : 0.0f), inner_r = width / 2 - (right_arm ? arm_w : 0.0f);

  float base_top = seat_y - cushion_t;
  b.add(upholstery, box({-width / 2, leg_h, -depth / 2}, {width / 2, base_top, depth / 2}));
  b.add(upholstery, box({-width / 2, leg_h, -depth / 2}, {width / 2, seat_y + back_h, -depth / 2 + back_t}));
  float chaise_w = r.uniform(0.35f, 0.6f), chaise_len = r.uniform(0.3f, 0.6f);
  if (chaise) b.add(upholstery, box({width / 2 - chaise_w, leg_h, depth / 2 - 0.02f}, {width / 2, base_top, depth / 2 + chaise_len}));

  for (int side = 0; side < 2; ++side) {
    if (!(side == 0 ? left_arm : right_arm)) continue;
    float x0 = side == 0 ? -width / 2 : width / 2 - arm_w, x1 = x0 + arm_w;
    float top = seat_y + arm_h, z1 = depth / 2 - arm_front;
    b.add(upholstery, box({x0, leg_h, -depth / 2}, {x1, round_arms ? top - arm_w / 2 : top, z1}));
    if (round_arms) b.add(upholstery, cylinder({0.5f * (x0 + x1), top - arm_w / 2, -depth / 2}, {0.5f * (x0 + x1), top - arm_w / 2, z1}, arm_w / 2, 14));
  }

  // Seat cushions side by side; back cushions leaning on the back above them.
  int count = std::min(r.range(1, 4), std::max(1, int((inner_r - inner_l) / 0.3f)));
  bool back_cushions = r.chance(0.5);
  float lean_t = b.thick(r.uniform(0.08f, 0.15f)), lean = r.uniform(0.05f, 0.25f);
  float seat_z0 = -depth / 2 + back_t + (back_cushions ? lean_t * 0.6f : 0.0f);
  float gap = 0.01f, cell = (inner_r - inner_l) / float(count);
  for (int i = 0; i < count; ++i) {
    float x0 = inner_l + float(i) * cell + (i > 0 ? gap / 2 : 0.0f), x1 = inner_l + float(i + 1) * cell - (i + 1 < count ? gap / 2 : 0.0f);
    float z1 = (chaise && i == count - 1) ? depth / 2 + chaise_len : depth / 2;
    if (chaise && i == count - 1) x0 = std::min(x0, width / 2 - chaise_w);
    b.add(cushions, box({x0, base_top - 0.01f, seat_z0}, {x1, seat_y, z1}));
    if (back_cushions) {
      glm::mat4 frame = back_frame({0.5f * (x0 + x1), seat_y - 0.01f, -depth / 2 + back_t + lean_t * 0.3f}, lean);
      b.add(cushions, transformed(box({-(x1 - x0) / 2, 0, -lean_t / 2}, {(x1 - x0) / 2, back_h * 0.9f, lean_t / 2}), frame));
    }
  }

  if (leg_h > 0) {
    int legs_mat = b.material("legs", r.chance(0.5) ? Finish::wood : Finish::metal, 0.2);
    float leg_t = b.thick(r.uniform(0.035f, 0.07f)), inset = r.uniform(0.02f, 0.06f), taper = r.chance(0.5) ? r.uniform(0.5f, 0.9f) : 1.0f;
    bool round = r.chance(0.5);
    std::vector<glm::vec2> spots = {{-width / 2 + inset, -depth / 2 + inset}, {width / 2 - inset, -depth / 2 + inset}, {-width / 2 + inset, depth / 2 - inset}};
    spots.push_back(chaise ? glm::vec2(width / 2 - inset, depth / 2 + chaise_len - inset) : glm::vec2(width / 2 - inset, depth / 2 - inset));
    if (chaise) spots.push_back({width / 2 - chaise_w + inset, depth / 2 + chaise_len - inset});
    if (width > 1.3f) spots.insert(spots.end(), {{0, -depth / 2 + inset}, {0, depth / 2 - inset}});
    for (glm::vec2 s : spots) add_leg(b, legs_mat, {s.x, 0, s.y}, {s.x, leg_h + 0.02f, s.y}, leg_t, round, taper);
  }
}

void build_bench(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  float length = r.uniform(0.9f, 1.8f), depth = r.uniform(0.28f, 0.5f), seat_y = r.uniform(0.35f, 0.5f);
  float seat_t = b.thick(r.uniform(0.03f, 0.07f)), seat_bottom = seat_y - seat_t;
  Finish seat_finish = r.chance(0.6) ? Finish::wood : frame_finish(r);
  int seat = b.material("seat", seat_finish, 0.6);
  int frame = r.chance(0.5) ? seat : b.material("frame", r.chance(0.7) ? Finish::metal : Finish::wood, 0.2);

  float gap = r.uniform(0.01f, 0.03f);
  int slats = r.chance(0.5) ? std::min(r.range(3, 6), int((depth + gap) / (b.min_thickness() * 1.1f + gap))) : 1;
  if (slats < 2) slats = 1, gap = 0;
  float slat_d = (depth - gap * float(slats - 1)) / float(slats);
  for (int i = 0; i < slats; ++i) {
    float z0 = -depth / 2 + float(i) * (slat_d + gap);
    b.add(seat, box({-length / 2, seat_bottom, z0}, {length / 2, seat_y, z0 + slat_d}));
  }

  // Supports at both ends (and the middle of a long bench), set in from the ends.
  double kind_roll = r.unit();
  enum { legs, panels, frames } kind = kind_roll < 0.35 ? legs : kind_roll < 0.65 ? panels : frames;
  float inset = r.uniform(0.02f, 0.15f) * length, t = b.thick(r.uniform(0.03f, 0.07f));
  std::vector<float> stations = {-length / 2 + inset, length / 2 - inset};
  if (length > 1.3f && kind != panels) stations.push_back(0);
  bool round = r.chance(0.4);
  float splay = r.chance(0.4) ? r.uniform(0.01f, 0.05f) : 0.0f;
  for (float x : stations) {
    if (kind == legs) {
      for (float sz : {-1.0f, 1.0f}) {
        float z = sz * (depth / 2 - t / 2 - 0.02f);
        add_leg(b, frame, {x, 0, z + sz * splay}, {x, seat_bottom + seat_t / 2, z}, t, round, 1.0f);
      }
    } else if (kind == panels) {
      b.add(frame, box({x - t / 2, 0, -depth / 2 + 0.02f}, {x + t / 2, seat_bottom + 0.005f, depth / 2 - 0.02f}));
    } else {  // an A-frame: two splayed legs on a foot, under a cross bar
      float foot = depth * r.uniform(0.5f, 0.7f);
      b.add(frame, beam({x, 0, -foot}, {x, seat_bottom + 0.01f, -depth * 0.3f}, t, t));
      b.add(frame, beam({x, 0, foot}, {x, seat_bottom + 0.01f, depth * 0.3f}, t, t));
      b.add(frame, box({x - t / 2, 0, -foot - t / 2}, {x + t / 2, t, foot + t / 2}));
      b.add(frame, box({x - t / 2, seat_bottom - t, -depth / 2 + 0.01f}, {x + t / 2, seat_bottom + 0.005f, depth / 2 - 0.01f}));
    }
  }

  if (r.chance(0.55)) {  // a backrest on posts at the supports
    float height = r.uniform(0.15f, 0.45f), tilt = r.uniform(0.05f, 0.3f), back_t = b.thick(r.uniform(0.025f, 0.05f));
    glm::mat4 frame_m = back_frame({0, seat_y - seat_t * 0.5f, -depth / 2 + back_t / 2}, tilt);
    float post = b.thick(r.uniform(0.03f, 0.06f));
    for (float x : stations) b.add(frame, transformed(box({x - post / 2, 0, -back_t / 2 - post}, {x + post / 2, height, back_t / 2 - post * 0.2f}), frame_m));
    int rails = r.chance(0.4) ? 1 : std::max(1, std::min(r.range(2, 3), int(height / (2.2f * b.min_thickness()))));
    float rail_h = rails == 1 ? height * r.uniform(0.5f, 0.9f) : b.thick(height / float(2 * rails));
    for (int i = 0; i < rails; ++i) {
      float y1 = height - float(i) * height / float(rails);
      b.add(seat, transformed(box({-length / 2, y1 - rail_h, -back_t / 2}, {length / 2, y1, back_t / 2}), frame_m));
    }
    if (r.chance(0.5)) {  // armrests at the ends
      float arm_h = r.uniform(0.15f, 0.25f), pad_w = b.thick(r.uniform(0.04f, 0.08f)), pad_t = b.thick(0.03f);
      for (float sx : {-1.0f, 1.0f}) {
        float x = sx * (length / 2 - inset);
        b.add(frame, box({x - post / 2, seat_bottom, depth / 2 - 0.05f - post}, {x + post / 2, seat_y + arm_h, depth / 2 - 0.05f}));
        b.add(frame, box({x - pad_w / 2, seat_y + arm_h - pad_t, -depth / 2}, {x + pad_w / 2, seat_y + arm_h, depth / 2}));
      }
    }
  }
}

}  // namespace nvs::data
