// Cabinets, lamps and tables. Units: about 1 across, y up, the front towards +z.
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "shape_categories.hpp"
#include "shape_parts.hpp"

namespace nvs::data {

namespace {

using glm::vec2;
using glm::vec3;
using namespace parts;

constexpr float kTau = 6.2831853f;

Finish body_finish(ShapeRng& r) {
  int k = r.pick(4);
  return k == 0 ? Finish::wood : k == 1 ? Finish::light : k == 2 ? Finish::plastic : Finish::metal;
}

// A cabinet front cell: a door or a drawer front standing proud of the body face at z, and its
// handle (a bar or a knob) near `grip` (relative to the cell: 0..1 across, 0..1 up).
void add_front(ShapeBuilder& b, int fronts, int handles, vec2 lo, vec2 hi, float z, vec2 grip, bool vertical_bar, bool knob) {
  const float gap = 0.006f, proud = 0.012f;
  b.add(fronts, box({lo.x + gap, lo.y + gap, z - 0.005f}, {hi.x - gap, hi.y - gap, z + proud}));
  vec3 at(lo.x + grip.x * (hi.x - lo.x), lo.y + grip.y * (hi.y - lo.y), z + proud);
  if (knob) {
    b.add(handles, ellipsoid(at + vec3(0, 0, 0.012f), vec3(0.014f, 0.014f, 0.014f), 10, 6));
    return;
  }
  float len = std::min(0.12f, 0.5f * (vertical_bar ? hi.y - lo.y : hi.x - lo.x));
  vec3 half = vertical_bar ? vec3(0.008f, len / 2, 0.008f) : vec3(len / 2, 0.008f, 0.008f);
  b.add(handles, box(at - half + vec3(0, 0, 0.008f), at + half + vec3(0, 0, 0.008f)));
}

}  // namespace

void build_cabinet(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  float width = r.uniform(0.35f, 1.6f), height = r.uniform(0.35f, 1.9f), depth = r.uniform(0.25f, 0.65f);
  Finish finish = body_finish(r);
  int body = b.material("body", finish, finish == Finish::wood ? 0.6 : 0.15);
  int fronts = r.chance(0.5) ? b.detail("fronts", finish, 0.3) : b.detail("fronts", body_finish(r), 0.2);
  int handles = b.detail("handles", b.color(Finish::metal));
  float panel = b.thick(r.uniform(0.02f, 0.04f));

  double base_roll = r.unit();
  float base_h = 0;
  if (base_roll < 0.4) {  // a recessed plinth
    base_h = b.thick(r.uniform(0.03f, 0.1f));
    float inset = r.uniform(0.01f, 0.04f);
    b.add(body, box({-width / 2 + inset, 0, -depth / 2 + inset}, {width / 2 - inset, base_h + 0.01f, depth / 2 - inset}));
  } else if (base_roll < 0.7) {  // four legs
    base_h = b.thick(r.uniform(0.05f, 0.25f));
    float leg = b.thick(r.uniform(0.03f, 0.06f)), inset = r.uniform(0.0f, 0.04f);
    bool round = r.chance(0.5);
    for (float sx : {-1.0f, 1.0f})
      for (float sz : {-1.0f, 1.0f}) {
        vec3 top(sx * (width / 2 - inset - leg / 2), base_h + 0.01f, sz * (depth / 2 - inset - leg / 2));
        vec3 foot = top * vec3(1, 0, 1);
        if (round) b.add(body, frustum(foot, top, b.radius(leg * 0.35f), leg / 2, 10));
        else b.add(body, beam(foot, top, leg, leg));
      }
  }
  float y0 = base_h, y1 = base_h + height, front = depth / 2;

  if (r.chance(0.3)) {  // open shelving: a carcass of panels, perhaps books, perhaps a closed bottom
    b.add(body, box({-width / 2, y0, -depth / 2}, {-width / 2 + panel, y1, depth / 2}));
    b.add(body, box({width / 2 - panel, y0, -depth / 2}, {width / 2, y1, depth / 2}));
    b.add(body, box({-width / 2, y0, -depth / 2}, {width / 2, y0 + panel, depth / 2}));
    b.add(body, box({-width / 2, y1 - panel, -depth / 2}, {width / 2, y1, depth / 2}));
    b.add(body, box({-width / 2, y0, -depth / 2}, {width / 2, y1, -depth / 2 + panel}));
    float closed_top = y0;
    if (r.chance(0.4)) {
      closed_top = y0 + height * r.uniform(0.25f, 0.45f);
      b.add(body, box({-width / 2, y0, depth / 2 - panel}, {width / 2, closed_top, depth / 2}));
      int doors = width > 0.7f ? 2 : 1;
      for (int i = 0; i < doors; ++i) {
        float x0 = -width / 2 + width * float(i) / float(doors), x1 = -width / 2 + width * float(i + 1) / float(doors);
        add_front(b, fronts, handles, {x0, y0}, {x1, closed_top}, front, {i == 0 && doors == 2 ? 0.85f : 0.15f, 0.8f}, true, false);
      }
    }
    int shelves = std::max(1, std::min(r.range(1, 5), int((y1 - closed_top) / 0.2f)));
    bool books = r.chance(0.4);
    int book_colors[3] = {-1, -1, -1};
    if (books)
      for (int& c : book_colors) c = b.material("books" + std::to_string(&c - book_colors), Finish::vivid);
    float spacing = (y1 - panel - closed_top) / float(shelves + 1);
    for (int i = 0; i <= shelves; ++i) {
      float y = closed_top + spacing * float(i);
      if (i > 0) b.add(body, box({-width / 2, y, -depth / 2}, {width / 2, y + panel, depth / 2 - 0.01f}));
      if (!books || !r.chance(0.6)) continue;
      float x = -width / 2 + panel + r.uniform(0.0f, 0.3f) * width;
      int count = r.range(3, 10);
      for (int k = 0; k < count; ++k) {
        float t = b.thick(r.uniform(0.02f, 0.05f)), h = std::min(spacing * r.uniform(0.6f, 0.9f), spacing - 0.01f);
        if (x + t > width / 2 - panel || h < b.min_thickness()) break;
        int c = book_colors[r.pick(3)];
        float front_z = std::max(depth / 2 - r.uniform(0.03f, 0.1f), -depth / 2 + panel + b.min_thickness());
        b.add(c, box({x, y + panel, -depth / 2 + panel}, {x + t, y + panel + h, front_z}));
        x += t;
      }
    }
  } else {  // a closed carcass; its front divided into columns of drawers and doors
    b.add(body, box({-width / 2, y0, -depth / 2}, {width / 2, y1, depth / 2}));
    int columns = std::max(1, std::min(r.range(1, 3), int(width / 0.3f)));
    bool knobs = r.chance(0.4), no_handles = r.chance(0.1);
    int h = no_handles ? -1 : handles;
    for (int c = 0; c < columns; ++c) {
      float x0 = -width / 2 + width * float(c) / float(columns), x1 = -width / 2 + width * float(c + 1) / float(columns);
      int layout = r.pick(3);  // 0: one door, 1: drawers, 2: drawers over a door
      int drawers = layout == 0 ? 0 : std::max(1, std::min(r.range(1, 5), int(height / 0.12f)));
      float split = layout == 2 ? y1 - height * r.uniform(0.15f, 0.4f) : layout == 1 ? y0 : y1;
      if (layout == 2) drawers = std::max(1, std::min(drawers, int((y1 - split) / 0.1f)));
      for (int d = 0; d < drawers; ++d) {
        float d0 = split + (y1 - split) * float(d) / float(drawers), d1 = split + (y1 - split) * float(d + 1) / float(drawers);
        if (h < 0) b.add(fronts, box({x0 + 0.006f, d0 + 0.006f, front - 0.005f}, {x1 - 0.006f, d1 - 0.006f, front + 0.012f}));
        else add_front(b, fronts, h, {x0, d0}, {x1, d1}, front, {0.5f, 0.5f}, false, knobs);
      }
      if (split > y0 + 0.05f) {
        float grip_x = columns == 1 ? 0.85f : (c % 2 == 0 ? 0.85f : 0.15f);
        if (h < 0) b.add(fronts, box({x0 + 0.006f, y0 + 0.006f, front - 0.005f}, {x1 - 0.006f, split - 0.006f, front + 0.012f}));
        else add_front(b, fronts, h, {x0, y0}, {x1, split}, front, {grip_x, 0.8f}, true, knobs);
      }
    }
  }
  if (r.chance(0.4)) {  // a top that overhangs
    float over = r.uniform(0.01f, 0.05f), t = b.thick(r.uniform(0.02f, 0.04f));
    b.add(body, box({-width / 2 - over, y1 - 0.005f, -depth / 2 - over * 0.3f}, {width / 2 + over, y1 + t, depth / 2 + over}));
  }
}

void build_table(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  double shape_roll = r.unit();
  enum { rect, round, oval } shape = shape_roll < 0.6 ? rect : shape_roll < 0.85 ? round : oval;
  float width = r.uniform(0.6f, 1.8f);
  float depth = shape == rect ? width * r.uniform(0.35f, 1.0f) : shape == round ? width : width * r.uniform(0.5f, 0.8f);
  float height = r.uniform(0.3f, 1.05f), top_t = b.thick(r.uniform(0.025f, 0.08f)), under = height - top_t;
  Finish top_finish = r.chance(0.6) ? Finish::wood : body_finish(r);
  int top = b.material("top", top_finish, 0.5);
  int frame = r.chance(0.5) ? top : b.material("frame", r.chance(0.6) ? Finish::metal : Finish::wood, 0.2);

  if (shape == rect) {
    float corner = r.chance(0.5) ? r.uniform(0.0f, 0.12f) : 0.0f;
    b.add(top, slab(rounded_rect({-width / 2, -depth / 2}, {width / 2, depth / 2}, corner), under, height));
  } else {
    b.add(top, transformed(cylinder({0, under, 0}, {0, height, 0}, width / 2, 28), glm::scale(glm::mat4(1.0f), {1, 1, depth / width})));
  }

  double base_roll = r.unit();
  enum { legs, pedestal, trestle, desk } base = base_roll < 0.5 ? legs : base_roll < 0.75 ? pedestal : base_roll < 0.9 ? trestle : desk;
  if (shape != rect && (base == trestle || base == desk)) base = legs;
  float leg_t = b.thick(r.uniform(0.03f, 0.09f));

  if (base == legs) {
    std::vector<vec2> spots;
    float inset = r.uniform(0.02f, 0.1f) * std::min(width, depth);
    if (shape == rect) {
      float hx = width / 2 - inset - leg_t / 2, hz = depth / 2 - inset - leg_t / 2;
      spots = {{-hx, -hz}, {hx, -hz}, {hx, hz}, {-hx, hz}};
      if (width > 1.4f && r.chance(0.5)) spots.insert(spots.end(), {{0, -hz}, {0, hz}});
    } else {
      int n = r.range(3, 4);
      for (int i = 0; i < n; ++i) {
        float a = kTau * (float(i) + 0.5f) / float(n);
        spots.push_back({(width / 2 - inset - leg_t) * std::cos(a), (depth / 2 - inset - leg_t) * std::sin(a)});
      }
    }
    bool round_legs = r.chance(0.5);
    float splay = r.chance(0.3) ? r.uniform(0.02f, 0.08f) : 0.0f, taper = r.chance(0.4) ? r.uniform(0.5f, 0.9f) : 1.0f;
    std::vector<vec3> feet, tops;
    for (vec2 s : spots) {
      vec2 out = glm::length(s) > 0 ? glm::normalize(s) * splay : vec2(0);
      tops.push_back({s.x, under + 0.01f, s.y});
      feet.push_back({s.x + out.x, 0, s.y + out.y});
      if (round_legs) b.add(frame, frustum(feet.back(), tops.back(), b.radius(leg_t * taper / 2), leg_t / 2, 12));
      else b.add(frame, beam(feet.back(), tops.back(), leg_t, leg_t));
    }
    size_t ring = shape == rect ? 4 : spots.size();  // the outer legs, in order around the top
    if (r.chance(0.4)) {  // an apron under the top's edge
      float apron = b.thick(r.uniform(0.04f, 0.12f)), t = b.thick(r.uniform(0.015f, 0.03f));
      for (size_t i = 0; i < ring; ++i) {
        vec3 a = tops[i], c = tops[(i + 1) % ring];
        b.add(frame, beam({a.x, under - apron / 2, a.z}, {c.x, under - apron / 2, c.z}, t, apron));
      }
    }
    float low = under * r.uniform(0.15f, 0.35f);
    auto at = [&](size_t i) { return feet[i] + (tops[i] - feet[i]) * (low / tops[i].y); };
    if (shape == rect && r.chance(0.2)) {  // a shelf low between the legs
      float t = b.thick(r.uniform(0.02f, 0.04f));
      vec3 lo = glm::min(at(0), at(2)), hi = glm::max(at(0), at(2));
      b.add(top, box({lo.x, low - t / 2, lo.z}, {hi.x, low + t / 2, hi.z}));
    } else if (r.chance(0.3)) {  // stretchers around the legs
      float s = b.thick(leg_t * 0.6f);
      for (size_t i = 0; i < ring; ++i) b.add(frame, beam(at(i), at((i + 1) % ring), s, s));
    }
  } else if (base == pedestal) {
    int count = shape == rect && width > 1.2f ? 2 : 1;
    float column = b.radius(r.uniform(0.03f, 0.1f));
    bool cross_feet = r.chance(0.5);
    float foot_r = std::min(width, depth) * r.uniform(0.25f, 0.45f), foot_t = b.thick(r.uniform(0.02f, 0.06f));
    for (int i = 0; i < count; ++i) {
      float x = count == 1 ? 0.0f : (i == 0 ? -width * 0.3f : width * 0.3f);
      b.add(frame, cylinder({x, foot_t * 0.5f, 0}, {x, under + 0.01f, 0}, column, 16));
      if (cross_feet) {
        int feet = 4;
        for (int k = 0; k < feet; ++k) {
          float a = kTau * float(k) / float(feet) + 0.785f;
          b.add(frame, beam({x, foot_t / 2, 0}, {x + foot_r * std::cos(a), foot_t / 2, foot_r * std::sin(a)}, foot_t, foot_t));
        }
      } else {
        b.add(frame, frustum({x, 0, 0}, {x, foot_t, 0}, foot_r, foot_r * 0.8f, 24));
      }
    }
  } else if (base == trestle) {  // a slab leg near each end on a foot, and a stretcher between them
    float inset = width * r.uniform(0.08f, 0.2f), t = b.thick(r.uniform(0.03f, 0.07f)), span = depth * r.uniform(0.4f, 0.8f);
    for (float sx : {-1.0f, 1.0f}) {
      float x = sx * (width / 2 - inset);
      b.add(frame, box({x - t / 2, 0, -span / 2}, {x + t / 2, under + 0.01f, span / 2}));
      b.add(frame, box({x - t, 0, -depth * 0.45f}, {x + t, b.thick(0.04f), depth * 0.45f}));
    }
    float s = b.thick(r.uniform(0.03f, 0.07f)), y = under * r.uniform(0.2f, 0.6f);
    b.add(frame, box({-width / 2 + inset, y - s / 2, -s / 2}, {width / 2 - inset, y + s / 2, s / 2}));
  } else {  // a desk: a drawer pedestal at one end, legs or a panel at the other
    float side = r.chance(0.5) ? 1.0f : -1.0f, ped_w = width * r.uniform(0.25f, 0.4f);
    float x0 = side > 0 ? width / 2 - ped_w - 0.02f : -width / 2 + 0.02f, x1 = x0 + ped_w;
    b.add(frame, box({x0, 0, -depth / 2 + 0.03f}, {x1, under + 0.01f, depth / 2 - 0.03f}));
    int fronts = b.detail("drawers", top_finish, 0.3), handles = b.detail("handles", b.color(Finish::metal));
    int drawers = std::max(1, std::min(r.range(2, 4), int(under / 0.12f)));
    for (int d = 0; d < drawers; ++d) {
      float d0 = under * float(d) / float(drawers), d1 = under * float(d + 1) / float(drawers);
      add_front(b, fronts, handles, {x0, d0}, {x1, d1}, depth / 2 - 0.03f, {0.5f, 0.5f}, false, false);
    }
    float far = -side * (width / 2 - 0.02f - leg_t / 2);
    if (r.chance(0.5)) {
      b.add(frame, box({far - leg_t / 2, 0, -depth / 2 + 0.03f}, {far + leg_t / 2, under + 0.01f, depth / 2 - 0.03f}));
    } else {
      for (float sz : {-1.0f, 1.0f}) b.add(frame, beam({far, 0, sz * (depth / 2 - 0.03f - leg_t / 2)}, {far, under + 0.01f, sz * (depth / 2 - 0.03f - leg_t / 2)}, leg_t, leg_t));
    }
  }
}

void build_lamp(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  double kind_roll = r.unit();
  enum { table_lamp, desk_lamp, floor_lamp, multi_arm } kind =
      kind_roll < 0.35 ? table_lamp : kind_roll < 0.65 ? desk_lamp : kind_roll < 0.9 ? floor_lamp : multi_arm;
  int k = r.pick(4);
  int body = b.material("body", k == 0 ? Finish::metal : k == 1 ? Finish::vivid : k == 2 ? Finish::wood : Finish::plastic, 0.15);
  int shade = kind == desk_lamp && r.chance(0.6) ? body : b.material("shade", r.chance(0.5) ? Finish::fabric : Finish::light, 0.4);
  int bulb = b.detail("bulb", glm::vec3(1.0f, 0.95f, 0.8f));
  float rod_r = b.radius(r.uniform(0.012f, 0.03f));

  // The base: a disc, a square block or a dome, `base_t` tall.
  float base_r = r.uniform(0.1f, 0.22f), base_t = b.thick(r.uniform(0.02f, 0.06f));
  int base_kind = r.pick(3);
  if (base_kind == 0) b.add(body, frustum({0, 0, 0}, {0, base_t, 0}, base_r, base_r * r.uniform(0.7f, 1.0f), 24));
  else if (base_kind == 1) b.add(body, box({-base_r, 0, -base_r}, {base_r, base_t, base_r}));
  else b.add(body, lathe({0, 0, 0}, {{base_r, 0}, {base_r * 0.9f, base_t * 0.6f}, {base_r * 0.5f, base_t}, {0, base_t * 1.3f}}, 24));

  auto add_shade = [&](vec3 apex_end, vec3 open_end, float r0, float r1) {
    b.add(shade, frustum(apex_end, open_end, r0, r1, 20));
    vec3 dir = glm::normalize(open_end - apex_end);
    b.add(bulb, ellipsoid(open_end + dir * 0.01f, vec3(std::min(r1 * 0.4f, 0.05f)), 10, 6));
  };

  if (kind == table_lamp) {  // a turned body on the base, a shade over its top
    float body_h = r.uniform(0.2f, 0.5f), body_r = r.uniform(0.04f, 0.14f);
    std::vector<vec2> profile = {{body_r * r.uniform(0.5f, 1.0f), 0}};
    int points = r.range(2, 4);
    for (int i = 1; i <= points; ++i) {
      float radius = b.radius(body_r * r.uniform(0.3f, 1.0f));
      profile.push_back({radius, body_h * float(i) / float(points)});
    }
    profile.push_back({0, body_h + 0.005f});
    b.add(body, lathe({0, base_t - 0.005f, 0}, profile, 18));
    float top = base_t + body_h, shade_h = r.uniform(0.15f, 0.35f), shade_r = r.uniform(0.14f, 0.3f);
    float shade_y = top + r.uniform(-0.3f, 0.3f) * shade_h;
    b.add(body, cylinder({0, top - 0.01f, 0}, {0, shade_y + shade_h * 0.8f, 0}, rod_r, 10));
    b.add(shade, frustum({0, shade_y, 0}, {0, shade_y + shade_h, 0}, shade_r, shade_r * r.uniform(0.5f, 1.0f), 24));
  } else if (kind == desk_lamp) {  // a two-segment arm with joints and a cone head facing forward
    float l1 = r.uniform(0.25f, 0.45f), l2 = r.uniform(0.25f, 0.45f);
    float a1 = r.uniform(-0.6f, 0.2f), a2 = r.uniform(0.8f, 1.6f);  // from vertical, + leans forward (+z)
    vec3 p0(0, base_t, -base_r * 0.3f), p1 = p0 + l1 * vec3(0, std::cos(a1), std::sin(a1)), p2 = p1 + l2 * vec3(0, std::cos(a2), std::sin(a2));
    bool double_rod = r.chance(0.4);
    for (float dx : double_rod ? std::vector<float>{-1.5f * rod_r, 1.5f * rod_r} : std::vector<float>{0.0f}) {
      b.add(body, cylinder(p0 + vec3(dx, 0, 0), p1 + vec3(dx, 0, 0), rod_r, 10));
      b.add(body, cylinder(p1 + vec3(dx, 0, 0), p2 + vec3(dx, 0, 0), rod_r, 10));
    }
    float joint = rod_r * (double_rod ? 3.0f : 1.8f);
    b.add(body, ellipsoid(p0, vec3(joint), 12, 6));
    b.add(body, ellipsoid(p1, vec3(joint), 12, 6));
    b.add(body, ellipsoid(p2, vec3(joint), 12, 6));
    float pitch = r.uniform(0.3f, 1.3f), head_len = r.uniform(0.1f, 0.2f), mouth = r.uniform(0.06f, 0.14f);
    vec3 dir(0, -std::cos(pitch), std::sin(pitch));  // pitch 0 looks straight down
    add_shade(p2 - dir * joint * 0.5f, p2 + dir * head_len, b.radius(mouth * 0.3f), mouth);
  } else if (kind == floor_lamp) {
    float pole_h = r.uniform(1.2f, 1.8f);
    if (r.chance(0.4)) {  // an arc: up, then over in a curve, a dome shade hanging down
      float reach = r.uniform(0.4f, 0.9f), rise = r.uniform(0.2f, 0.4f);
      std::vector<vec3> arc = {{0, base_t * 0.5f, 0}, {0, pole_h - rise, 0}};
      for (int i = 1; i <= 5; ++i) {
        float t = float(i) / 5.0f * 1.5707963f;
        arc.push_back({0, pole_h - rise + rise * std::sin(t) * 1.2f - (i == 5 ? 0.05f : 0.0f), reach * (1 - std::cos(t))});
      }
      b.add(body, rod(arc, rod_r, 10));
      vec3 end = arc.back();
      float dome = std::max(r.uniform(0.12f, 0.25f), b.min_thickness() / 0.7f);  // 0.75 * dome tall
      b.add(shade, lathe(end - vec3(0, dome * 0.7f, 0), {{dome, 0}, {dome * 0.85f, dome * 0.4f}, {dome * 0.5f, dome * 0.65f}, {0, dome * 0.75f}}, 20));
      b.add(bulb, ellipsoid(end - vec3(0, dome * 0.7f, 0), vec3(dome * 0.3f), 10, 6));
    } else {
      b.add(body, cylinder({0, base_t * 0.5f, 0}, {0, pole_h, 0}, rod_r, 10));
      float shade_h = r.uniform(0.15f, 0.35f), wide = r.uniform(0.14f, 0.3f), narrow = wide * r.uniform(0.2f, 0.8f);
      if (r.chance(0.3)) b.add(shade, frustum({0, pole_h - shade_h * 0.5f, 0}, {0, pole_h + shade_h * 0.5f, 0}, b.radius(narrow), wide, 24));  // torchiere
      else b.add(shade, frustum({0, pole_h - shade_h * 0.8f, 0}, {0, pole_h + shade_h * 0.2f, 0}, wide, b.radius(narrow), 24));
    }
  } else {  // a pole with arms curving out and up, a small shade on each
    float pole_h = r.uniform(0.6f, 1.4f), reach = r.uniform(0.2f, 0.45f);
    b.add(body, cylinder({0, base_t * 0.5f, 0}, {0, pole_h, 0}, rod_r, 10));
    int arms = r.range(2, 4);
    float spin = r.uniform(0.0f, kTau), shade_h = r.uniform(0.08f, 0.16f), mouth = r.uniform(0.06f, 0.12f);
    for (int i = 0; i < arms; ++i) {
      float a = spin + kTau * float(i) / float(arms);
      vec3 out(std::sin(a), 0, std::cos(a));
      vec3 start(0, pole_h * 0.85f, 0), mid = start + out * reach * 0.7f + vec3(0, -0.05f, 0), end = start + out * reach + vec3(0, 0.1f, 0);
      b.add(body, rod({start, mid, end}, rod_r, 10));
      bool up = r.chance(0.5);
      vec3 open = end + vec3(0, up ? shade_h : -shade_h, 0);
      add_shade(end, open, b.radius(mouth * 0.3f), mouth);
    }
  }
}

}  // namespace nvs::data
