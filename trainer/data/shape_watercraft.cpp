// Watercraft: a lofted hull pointing its bow towards +z, a deck, and what stands on it. Units: the
// length is 1, y up.
#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <string>

#include "shape_categories.hpp"
#include "shape_parts.hpp"

namespace nvs::data {

namespace {

using glm::vec2;
using glm::vec3;
using namespace parts;

}  // namespace

void build_watercraft(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  int kind = r.pick(5);  // yacht, sailboat, cargo ship, warship, kayak
  enum { yacht, sailboat, cargo, warship, kayak };
  float beam_w = kind == yacht ? r.uniform(0.22f, 0.35f) : kind == sailboat ? r.uniform(0.2f, 0.32f) : kind == cargo ? r.uniform(0.12f, 0.2f)
               : kind == warship ? r.uniform(0.1f, 0.16f) : r.uniform(0.08f, 0.14f);
  float depth = kind == kayak ? b.thick(r.uniform(0.04f, 0.07f)) : r.uniform(0.07f, 0.13f);
  float fullness = kind == cargo ? r.uniform(3.5f, 6.0f) : r.uniform(1.8f, 3.0f);  // planform superellipse exponent
  float widest = kind == kayak ? 0.5f : r.uniform(0.3f, 0.45f), bow_rise = r.uniform(0.3f, 0.7f);
  float bilge = kind == cargo ? r.uniform(3.0f, 5.0f) : r.uniform(1.2f, 2.5f);  // section superellipse exponent
  beam_w = b.thick(beam_w);

  // Half-width and depth of the hull at t (0 stern, 1 bow).
  auto half_width = [&](float t) {
    float u = std::fabs(t - widest) / (t > widest ? 1 - widest : kind == kayak ? widest : 1.4f * widest);
    return beam_w / 2 * std::pow(std::max(0.0f, 1 - std::pow(std::min(u, 1.0f), fullness)), 1 / fullness);
  };
  auto hull_depth = [&](float t) {
    float f = std::max(0.0f, (t - 0.6f) / 0.4f), s = kind == kayak ? std::max(0.0f, (0.4f - t) / 0.4f) : 0.0f;
    return depth * (1 - bow_rise * f * f) * (1 - bow_rise * s * s);
  };
  const int stations = 11;
  std::vector<std::vector<vec3>> rings;
  std::vector<vec2> deck_right;  // (x, z)
  if (kind == kayak) rings.push_back({{0, depth * 0.9f, -0.5f}});
  for (int i = kind == kayak ? 1 : 0; i < stations; ++i) {
    float t = float(i) / float(stations), z = -0.5f + t, hw = half_width(t), d = hull_depth(t);
    std::vector<vec3> ring;
    for (int k = 0; k <= 8; ++k) {  // deck edge, down one side to the keel, up the other
      float a = kPi / 2 * float(k <= 4 ? k : 8 - k) / 4, side = k <= 4 ? 1.0f : -1.0f;
      float c = std::pow(std::cos(a), 2 / bilge), s = std::pow(std::sin(a), 2 / bilge);
      if (k == 4) ring.push_back({0, depth - d, z});
      else ring.push_back({side * hw * c, depth - d * s, z});
    }
    rings.push_back(ring);
    deck_right.push_back({hw, z});
  }
  rings.push_back({{0, depth, 0.5f}});
  Finish hull_finish = kind == kayak || kind == yacht ? Finish::vivid : r.chance(0.5) ? Finish::dark : Finish::vivid;
  int hull = b.material("hull", hull_finish, kind == kayak ? 0.3 : 0.1);
  int deck = b.material("deck", r.chance(0.5) ? Finish::wood : Finish::light, 0.4);
  int upper = b.material("superstructure", r.chance(0.7) ? Finish::light : Finish::metal, 0.05);
  int glass = b.detail("windows", b.color(Finish::glass));
  b.add(hull, loft(rings));

  std::vector<vec2> deck_outline;
  if (kind == kayak) deck_outline.push_back({0, -0.5f});
  for (vec2 p : deck_right) deck_outline.push_back({p.x * 1.02f, p.y});
  deck_outline.push_back({0, 0.5f});
  for (size_t i = deck_right.size(); i-- > 0;) deck_outline.push_back({-deck_right[i].x * 1.02f, deck_right[i].y});
  float deck_t = b.thick(r.uniform(0.015f, 0.03f));
  b.add(deck, slab(deck_outline, depth - 0.005f, depth + deck_t));
  float top = depth + deck_t;

  // A deckhouse tier: a side-profile trapezoid (raked front) across `w`, with a band of windows.
  auto tier = [&](float z0, float z1, float y0, float h, float w) {
    float rake = std::min(0.4f * (z1 - z0), h * r.uniform(0.3f, 1.2f));
    b.add(upper, side_prism({{z0, y0 - 0.005f}, {z1, y0 - 0.005f}, {z1 - rake, y0 + h}, {z0, y0 + h}}, -w / 2, w / 2));
    float wl = y0 + h * 0.45f, wh = y0 + h * 0.8f;
    float f0 = z1 - rake * 0.45f, f1 = z1 - rake * 0.8f;
    b.add(glass, side_prism({{z0 + 0.01f, wl}, {f0 - 0.008f, wl}, {f1 - 0.008f, wh}, {z0 + 0.01f, wh}}, -w / 2 - 0.004f, w / 2 + 0.004f));
  };
  auto funnel = [&](float z, float y0, float h, float radius) {
    int colour = b.material("funnel" + std::to_string(int(z * 1000)), Finish::vivid);
    vec3 base(0, y0 - 0.01f, z), end = base + vec3(0, h, -h * 0.2f);
    b.add(colour, frustum(base, end, radius, radius * 0.9f, 14));
  };

  if (kind == yacht) {
    int tiers = r.range(1, 3);
    float z0 = -0.5f + r.uniform(0.08f, 0.2f), z1 = r.uniform(0.1f, 0.3f), y = top;
    for (int i = 0; i < tiers && z1 - z0 > 0.1f; ++i) {
      float h = b.thick(r.uniform(0.04f, 0.07f)), w = beam_w * (0.75f - 0.12f * float(i));
      tier(z0, z1, y, h, b.thick(w));
      y += h;
      z0 += r.uniform(0.03f, 0.1f);
      z1 -= r.uniform(0.05f, 0.12f);
    }
    if (r.chance(0.5)) b.add(upper, cylinder({0, y - 0.01f, (z0 + z1) / 2}, {0, y + r.uniform(0.05f, 0.12f), (z0 + z1) / 2 - 0.02f}, b.radius(0.008f), 8));
  } else if (kind == sailboat) {
    tier(-0.5f + r.uniform(0.1f, 0.2f), r.uniform(-0.05f, 0.1f), top, b.thick(r.uniform(0.03f, 0.05f)), b.thick(beam_w * 0.55f));
    int sails = b.material("sails", Finish::light, 0.2);
    float mast_z = r.uniform(0.0f, 0.2f), mast_h = r.uniform(0.6f, 1.3f), boom = r.uniform(0.25f, 0.45f), boom_y = top + 0.06f;
    float spar = b.radius(r.uniform(0.005f, 0.01f)), sail_t = b.thick(0.01f);
    b.add(upper, cylinder({0, top - 0.01f, mast_z}, {0, top + mast_h, mast_z}, spar, 8));
    b.add(upper, cylinder({0, boom_y, mast_z}, {0, boom_y, mast_z - boom}, spar, 8));
    b.add(sails, side_prism({{mast_z - spar, boom_y + spar}, {mast_z - boom, boom_y + spar}, {mast_z - spar, top + mast_h * 0.97f}}, -sail_t / 2, sail_t / 2));
    if (r.chance(0.6)) b.add(sails, side_prism({{mast_z + spar, top + mast_h * 0.85f}, {mast_z + spar, top + 0.04f}, {0.5f - 0.06f, top + 0.03f}}, -sail_t / 2, sail_t / 2));
  } else if (kind == cargo) {
    float bridge_z = -0.5f + r.uniform(0.05f, 0.12f), bridge_len = r.uniform(0.08f, 0.14f), y = top;
    int tiers = r.range(2, 4);
    for (int i = 0; i < tiers; ++i) {
      float h = b.thick(r.uniform(0.03f, 0.05f));
      tier(bridge_z, bridge_z + bridge_len, y, h, b.thick(beam_w * (i == tiers - 1 ? 0.95f : 0.8f)));
      y += h;
    }
    funnel(bridge_z + 0.02f, top, y - top + r.uniform(0.02f, 0.06f), b.radius(r.uniform(0.015f, 0.03f)));
    int colours[4];
    for (int& c : colours) c = b.material("containers" + std::to_string(&c - colours), Finish::vivid);
    float box_h = b.thick(0.035f), start = bridge_z + bridge_len + 0.02f, end = 0.5f - r.uniform(0.12f, 0.2f);
    // Containers keep a gap of 0.006 between them and still are at least min_thickness across.
    int columns = std::max(1, std::min(3, int(beam_w * 0.8f / (b.thick(0.04f) + 0.01f))));
    int bays = std::max(1, std::min(r.range(3, 8), int((end - start) / (b.min_thickness() + 0.02f))));
    float bay = (end - start) / float(bays), col_w = beam_w * 0.8f / float(columns);
    for (int i = 0; i < bays; ++i) {
      float z0 = start + float(i) * bay + 0.005f, t = (z0 + 0.5f);
      float limit = half_width(std::min(t + bay, 1.0f)) * 2 * 0.9f;
      for (int c = 0; c < columns; ++c) {
        float x0 = -beam_w * 0.4f + float(c) * col_w;
        if (std::max(std::fabs(x0), std::fabs(x0 + col_w)) > limit / 2) continue;
        int stack = r.range(0, 3);
        for (int s = 0; s < stack; ++s) {
          int colour = colours[r.pick(4)];
          b.add(colour, box({x0 + 0.003f, top + float(s) * box_h, z0}, {x0 + col_w - 0.003f, top + float(s + 1) * box_h - 0.002f, z0 + bay - 0.01f}));
        }
      }
    }
  } else if (kind == warship) {
    float mid = r.uniform(-0.15f, 0.05f), len = r.uniform(0.15f, 0.3f), y = top;
    int tiers = r.range(1, 3);
    for (int i = 0; i < tiers && len - 0.06f * float(i) > 2 * b.min_thickness(); ++i) {
      float h = b.thick(r.uniform(0.03f, 0.05f));
      tier(mid - len / 2 + 0.02f * float(i), mid + len / 2 - 0.04f * float(i), y, h, b.thick(beam_w * (0.7f - 0.1f * float(i))));
      y += h;
    }
    b.add(upper, rod({{0, y - 0.01f, mid}, {0, y + r.uniform(0.08f, 0.18f), mid - 0.02f}}, b.radius(0.008f), 8));
    if (r.chance(0.6)) funnel(mid - len / 2 + 0.03f, top, y - top + 0.03f, b.radius(r.uniform(0.015f, 0.025f)));
    int turrets = r.range(1, 3);
    float gun = b.radius(0.006f), turret_r = b.radius(std::min(beam_w * 0.3f, r.uniform(0.02f, 0.035f)));
    for (int i = 0; i < turrets; ++i) {
      float z = i == 0 ? mid + len / 2 + 0.07f : i == 1 ? mid - len / 2 - 0.06f : mid + len / 2 + 0.16f;
      float dir = i == 1 ? -1.0f : 1.0f, h = b.thick(0.02f);
      b.add(upper, cylinder({0, top - 0.005f, z}, {0, top + h, z}, turret_r, 14));
      b.add(upper, cylinder({0, top + h * 0.6f, z}, {0, top + h * 0.6f, z + dir * (turret_r + r.uniform(0.04f, 0.08f))}, gun, 8));
    }
  } else {  // kayak: a cockpit and perhaps a paddle across the deck
    int cockpit = b.detail("cockpit", b.color(Finish::dark));
    float len = r.uniform(0.12f, 0.2f), wid = beam_w * 0.35f, z = r.uniform(-0.1f, 0.05f);
    b.add(cockpit, transformed(cylinder({0, top - 0.005f, 0}, {0, top + 0.004f, 0}, 1.0f, 16), glm::translate(glm::mat4(1.0f), {0, 0, z}) * glm::scale(glm::mat4(1.0f), {wid, 1, len / 2})));
    if (r.chance(0.5)) {
      int paddle = b.material("paddle", Finish::plastic);
      float reach = r.uniform(0.2f, 0.35f), shaft = b.radius(0.006f);
      b.add(paddle, cylinder({-reach, top + shaft, z + len}, {reach, top + shaft, z + len}, shaft, 8));
      for (float sx : {-1.0f, 1.0f}) b.add(paddle, box({sx * reach - 0.05f, top, z + len - b.thick(0.05f) / 2}, {sx * reach + 0.05f, top + b.thick(0.01f), z + len + b.thick(0.05f) / 2}));
    }
  }
}

}  // namespace nvs::data
