// Airplanes and cars: long things that point their nose (bonnet) towards +z. Units: the length
// is 1, y up.
#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <tuple>

#include "shape_categories.hpp"
#include "shape_parts.hpp"

namespace nvs::data {

namespace {

using glm::vec2;
using glm::vec3;
using namespace parts;

glm::mat4 mirror_x() { return glm::scale(glm::mat4(1.0f), {-1, 1, 1}); }

// A wing (or fin) lofted from the root section to the tip: airfoil-like sections in the plane of
// the chord (running towards -z from the leading edge) and `thickness_axis`.
Mesh wing(vec3 root_le, vec3 tip_le, float root_chord, float tip_chord, float thickness, vec3 thickness_axis) {
  // (fraction of the chord behind the leading edge, fraction of the thickness above the chord)
  static const vec2 kAirfoil[] = {{0, 0}, {0.12f, 0.42f}, {0.45f, 0.5f}, {1, 0.12f}, {1, -0.12f}, {0.45f, -0.45f}, {0.12f, -0.35f}};
  auto section = [&](vec3 le, float chord) {
    std::vector<vec3> ring;
    for (vec2 p : kAirfoil) ring.push_back(le + vec3(0, 0, -p.x * chord) + thickness_axis * (p.y * thickness));
    return ring;
  };
  return loft({section(root_le, root_chord), section(tip_le, tip_chord)});
}

// A body of revolution along z: (z, radius) stations from back to front, each ring an ellipse
// `squash` times as wide as it is tall, centred at height y(z); a zero radius is an apex.
Mesh fuselage(const std::vector<vec3>& stations, float squash, int segments) {  // (z, radius, centre y)
  std::vector<std::vector<vec3>> rings;
  for (vec3 s : stations) {
    vec3 c(0, s.z, s.x);
    if (s.y <= 0) rings.push_back({c});
    else rings.push_back(ellipse_ring(c, {s.y * squash, 0, 0}, {0, s.y, 0}, segments));
  }
  return loft(rings);
}

// A tyre with rounded shoulders about the y axis, centred at the origin.
Mesh tyre_mesh(float radius, float width) {
  return lathe({0, -width / 2, 0}, {{radius * 0.62f, 0}, {radius * 0.92f, 0}, {radius, width * 0.2f}, {radius, width * 0.8f}, {radius * 0.92f, width}, {radius * 0.62f, width}}, 18);
}

// Puts a part built about the y axis on an axle along x at `centre`.
glm::mat4 on_axle(vec3 centre) {
  return glm::translate(glm::mat4(1.0f), centre) * glm::rotate(glm::mat4(1.0f), kPi / 2, vec3(0, 0, 1));
}

// An open-wheel racing car: a narrow tub with a low nose, side pods, the driver's helmet, wings
// at both ends and big exposed wheels.
void build_race_car(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  int paint = b.material("paint", Finish::vivid, 0.2);
  int wings = r.chance(0.5) ? paint : b.material("wings", r.chance(0.5) ? Finish::dark : Finish::vivid);
  int tyres = b.material("tyres", b.color(Finish::dark));
  int hubs = b.detail("hubs", b.color(Finish::metal));
  int helmet = b.material("helmet", Finish::vivid);
  float width = r.uniform(0.38f, 0.5f), tub = b.thick(r.uniform(0.07f, 0.12f)), clear = r.uniform(0.015f, 0.03f);
  float front_r = r.uniform(0.065f, 0.09f), rear_r = front_r * r.uniform(1.0f, 1.25f);
  float front_w = b.thick(r.uniform(0.06f, 0.09f)), rear_w = b.thick(front_w * r.uniform(1.1f, 1.5f));
  float front_axle = r.uniform(0.22f, 0.32f), rear_axle = -r.uniform(0.3f, 0.38f);
  float top = clear + r.uniform(0.08f, 0.12f), nose_h = clear + b.thick(r.uniform(0.03f, 0.05f)), cockpit = r.uniform(-0.12f, 0.0f);
  float hump = r.uniform(0.02f, 0.06f);
  b.add(paint, side_prism({{-0.45f, clear}, {0.5f, clear}, {0.5f, nose_h}, {cockpit + 0.12f, top}, {cockpit - 0.15f, top + hump}, {-0.45f, clear + 0.06f}}, -tub / 2, tub / 2));
  float pod_w = b.thick(r.uniform(0.04f, 0.08f)), pod_h = b.thick(r.uniform(0.05f, 0.08f));
  float pod0 = rear_axle + rear_r + 0.03f, pod1 = front_axle - front_r - 0.06f;
  if (pod1 - pod0 > 0.1f)
    for (float sx : {-1.0f, 1.0f}) b.add(paint, box({sx > 0 ? tub / 2 - 0.01f : -tub / 2 - pod_w, clear, pod0}, {sx > 0 ? tub / 2 + pod_w : -tub / 2 + 0.01f, clear + pod_h, pod1}));
  b.add(helmet, ellipsoid({0, top + 0.015f, cockpit}, vec3(b.radius(0.03f)), 12, 8));
  b.add(paint, side_prism({{cockpit - 0.04f, top - 0.01f}, {cockpit - 0.22f, top - 0.01f}, {cockpit - 0.06f, top + hump + 0.05f}}, -b.thick(0.04f) / 2, b.thick(0.04f) / 2));

  float plate = b.thick(0.015f), chord = b.thick(0.08f);
  b.add(wings, box({-width / 2, clear, 0.5f - chord}, {width / 2, clear + plate, 0.5f}));
  float wing_y = top + hump + r.uniform(0.03f, 0.1f), span = width * r.uniform(0.35f, 0.45f);
  b.add(wings, box({-span, wing_y, -0.5f}, {span, wing_y + plate, -0.5f + chord}));
  for (float sx : {-1.0f, 1.0f}) {
    b.add(wings, box({sx * span - plate / 2, wing_y - 0.05f, -0.5f}, {sx * span + plate / 2, wing_y + 0.04f, -0.5f + chord}));
    b.add(wings, box({sx * width / 2 - plate / 2, clear, 0.5f - chord}, {sx * width / 2 + plate / 2, clear + b.thick(0.04f), 0.5f}));
  }
  b.add(wings, box({-plate / 2, clear + 0.03f, -0.48f}, {plate / 2, wing_y + 0.005f, -0.48f + plate}));

  bool arms = r.chance(0.6);
  for (auto [z, radius, w] : {std::tuple{front_axle, front_r, front_w}, std::tuple{rear_axle, rear_r, rear_w}})
    for (float sx : {-1.0f, 1.0f}) {
      vec3 centre(sx * (width / 2 - w / 2), radius, z);
      b.add(tyres, transformed(tyre_mesh(radius, w), on_axle(centre)));
      b.add(hubs, transformed(cylinder({0, -w / 2 - 0.004f, 0}, {0, w / 2 + 0.004f, 0}, radius * 0.6f, 14), on_axle(centre)));
      float arm0 = tub * 0.4f, arm1 = width / 2 - w * 0.9f;
      if (arms && arm1 - arm0 > b.min_thickness()) b.add(paint, cylinder({sx * arm0, radius, z}, {sx * arm1, radius, z}, b.radius(0.008f), 8));
    }
}

}  // namespace

void build_airplane(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  double kind_roll = r.unit();
  enum { airliner, fighter, light } kind = kind_roll < 0.45 ? airliner : kind_roll < 0.7 ? fighter : light;
  Finish paint = kind == fighter ? (r.chance(0.6) ? Finish::metal : Finish::vivid) : (r.chance(0.6) ? Finish::light : Finish::vivid);
  int body = b.material("fuselage", paint, 0.1);
  int wings = r.chance(0.6) ? body : b.material("wings", r.chance(0.5) ? paint : Finish::metal, 0.1);
  int engines = b.material("engines", Finish::metal, 0);
  int glass = b.detail("windows", b.color(Finish::glass));

  float radius = b.radius(kind == fighter ? r.uniform(0.035f, 0.06f) : r.uniform(0.04f, 0.07f));
  float squash = kind == fighter ? r.uniform(1.0f, 1.35f) : r.uniform(0.9f, 1.05f);
  float nose_len = kind == fighter ? r.uniform(0.15f, 0.3f) : r.uniform(0.06f, 0.16f);
  float tail_len = r.uniform(0.2f, 0.35f), upsweep = kind == fighter ? 0.0f : r.uniform(0.3f, 0.9f) * radius;
  float tail_end = b.radius(radius * (kind == fighter ? r.uniform(0.6f, 0.9f) : r.uniform(0.15f, 0.35f)));
  std::vector<vec3> stations;  // (z, radius, y)
  for (int i = 0; i <= 3; ++i) {  // tail cone, rising
    float t = float(i) / 3.0f;
    stations.push_back({-0.5f + t * tail_len, tail_end + (radius - tail_end) * std::sqrt(t), upsweep * (1 - t) * (1 - t)});
  }
  for (int i = 0; i < 5; ++i) {  // the nose, an ogive (fighters) or a blunt ellipse
    float t = float(i) / 5.0f;
    float shape = kind == fighter ? std::pow(1 - t, 0.75f) : std::sqrt(1 - t * t);
    stations.push_back({0.5f - nose_len * (1 - t), std::max(radius * shape, b.radius(radius * 0.3f)), kind == fighter ? 0.0f : -0.2f * radius * t});
  }
  stations.push_back({0.5f, 0, kind == fighter ? 0.0f : -0.2f * radius});
  b.add(body, fuselage(stations, squash, 16));

  // Main wings.
  float span = kind == fighter ? r.uniform(0.25f, 0.45f) : r.uniform(0.4f, 0.75f);
  float root_chord = kind == fighter ? r.uniform(0.3f, 0.5f) : kind == airliner ? r.uniform(0.15f, 0.3f) : r.uniform(0.12f, 0.2f);
  float taper = kind == fighter ? r.uniform(0.05f, 0.3f) : kind == airliner ? r.uniform(0.25f, 0.45f) : r.uniform(0.5f, 1.0f);
  float sweep = std::tan(kind == fighter ? r.uniform(0.6f, 1.0f) : kind == airliner ? r.uniform(0.35f, 0.65f) : r.uniform(0.0f, 0.14f));
  float dihedral = std::tan(kind == fighter ? r.uniform(-0.08f, 0.0f) : r.uniform(0.0f, 0.12f));
  float wing_z = kind == fighter ? r.uniform(-0.1f, 0.05f) : kind == airliner ? r.uniform(0.0f, 0.15f) : r.uniform(0.05f, 0.2f);
  float wing_y = kind == airliner ? -0.5f * radius : kind == light && r.chance(0.5) ? 0.7f * radius : 0.0f;
  float wing_t = b.thick(r.uniform(0.02f, 0.04f)), tip_chord = b.thick(root_chord * taper);
  vec3 root(radius * 0.3f, wing_y, wing_z), tip(span, wing_y + span * dihedral, wing_z - span * sweep);
  Mesh right_wing = wing(root, tip, root_chord, tip_chord, wing_t, {0, 1, 0});
  b.add(wings, right_wing);
  b.add(wings, transformed(right_wing, mirror_x()));
  auto wing_at = [&](float x) {  // leading edge and chord of the main wing at span position x
    float t = (x - root.x) / (tip.x - root.x);
    return std::pair<vec3, float>(root + t * (tip - root), root_chord + t * (tip_chord - root_chord));
  };

  // Tail: a fin (or two) and a horizontal stabiliser, low or on top of the fin.
  float fin_h = r.uniform(0.08f, 0.2f), fin_chord = r.uniform(0.1f, 0.2f), fin_sweep = std::tan(r.uniform(0.3f, 0.8f));
  float fin_t = b.thick(r.uniform(0.015f, 0.03f)), tail_y = upsweep * 0.6f;
  bool twin_fins = kind == fighter && r.chance(0.5);
  bool t_tail = kind != fighter && r.chance(0.25);
  float fin_z = -0.5f + fin_chord + 0.02f;
  if (twin_fins) {
    for (float sx : {-1.0f, 1.0f}) {
      vec3 base(sx * radius * 0.6f, tail_y + radius * 0.5f, fin_z), top = base + vec3(sx * fin_h * 0.25f, fin_h, -fin_h * fin_sweep);
      b.add(wings, wing(base, top, fin_chord, b.thick(fin_chord * 0.5f), fin_t, {1, 0, 0}));
    }
  } else {
    vec3 base(0, tail_y + radius * 0.6f, fin_z), top = base + vec3(0, fin_h, -fin_h * fin_sweep);
    b.add(wings, wing(base, top, fin_chord * 1.2f, b.thick(fin_chord * 0.6f), fin_t, {1, 0, 0}));
  }
  float stab_span = kind == fighter ? r.uniform(0.1f, 0.2f) : r.uniform(0.12f, 0.25f), stab_chord = r.uniform(0.07f, 0.14f);
  float stab_y = t_tail ? tail_y + radius * 0.6f + fin_h : tail_y, stab_z = t_tail ? fin_z - fin_h * fin_sweep : -0.5f + stab_chord + 0.01f;
  vec3 stab_root(t_tail ? 0.0f : radius * 0.3f, stab_y, stab_z), stab_tip(stab_span, stab_y + stab_span * 0.05f, stab_z - stab_span * fin_sweep * 0.6f);
  Mesh stab = wing(stab_root, stab_tip, stab_chord, b.thick(stab_chord * 0.5f), b.thick(wing_t * 0.8f), {0, 1, 0});
  b.add(wings, stab);
  b.add(wings, transformed(stab, mirror_x()));

  // Engines.
  if (kind == airliner) {
    bool rear = r.chance(0.2);
    int count = rear ? 2 : (r.chance(0.7) ? 2 : 4);
    float nacelle_r = b.radius(r.uniform(0.025f, 0.045f)), nacelle_len = r.uniform(0.1f, 0.18f);
    for (int i = 0; i < count / 2; ++i) {
      vec3 front;
      if (rear) {
        front = {radius + nacelle_r * 1.2f, tail_y + radius * 0.3f, -0.5f + tail_len + 0.02f};
      } else {
        float x = span * (count == 2 ? r.uniform(0.3f, 0.4f) : (i == 0 ? 0.28f : 0.58f));
        auto [le, chord] = wing_at(x);
        front = {x, le.y - nacelle_r - wing_t * 0.3f, le.z + nacelle_len * 0.5f};
        vec3 pylon_foot = front + vec3(0, 0, -nacelle_len * 0.5f), pylon_top(x, std::max(le.y + wing_t * 0.3f, pylon_foot.y + b.min_thickness()), le.z - chord * 0.4f);
        b.add(engines, beam(pylon_foot, pylon_top, b.thick(0.01f), b.thick(0.01f)));
      }
      Mesh nacelle = frustum(front, front - vec3(0, 0, nacelle_len), nacelle_r, nacelle_r * 0.7f, 14);
      if (rear) append(nacelle, beam({0, front.y, front.z - nacelle_len * 0.5f}, front - vec3(0, 0, nacelle_len * 0.5f), b.thick(0.01f), b.thick(0.01f)));
      b.add(engines, nacelle);
      b.add(engines, transformed(nacelle, mirror_x()));
    }
    for (float sx : {-1.0f, 1.0f})  // a band of cabin windows along each side
      b.add(glass, box({sx > 0 ? radius * squash * 0.9f : -radius * squash * 0.99f, radius * 0.2f, -0.5f + tail_len}, {sx > 0 ? radius * squash * 0.99f : -radius * squash * 0.9f, radius * 0.36f, 0.5f - nose_len * 1.2f}));
    // The cockpit glazing: a block that breaks out through the top of the nose.
    b.add(glass, box({-radius * 0.45f, radius * 0.25f, 0.5f - nose_len * 0.8f}, {radius * 0.45f, radius * 0.72f, 0.5f - nose_len * 0.5f}));
  } else if (kind == fighter) {
    b.add(glass, ellipsoid({0, radius * 0.7f, 0.5f - nose_len * 1.3f}, {radius * 0.55f, radius * 0.6f, nose_len * 0.8f}, 14, 8));
    b.add(engines, frustum({0, 0, -0.5f + 0.01f}, {0, 0, -0.5f + 0.01f - b.thick(r.uniform(0.03f, 0.06f))}, tail_end, tail_end * 0.85f, 14));
    if (r.chance(0.6)) {  // intakes at the wing roots
      for (float sx : {-1.0f, 1.0f}) {
        float x = sx * radius * squash * 0.9f, h = b.thick(radius * 0.9f);
        b.add(body, box({x - b.thick(radius * 0.4f) / 2, -h / 2, wing_z - 0.1f}, {x + b.thick(radius * 0.4f) / 2, h / 2, wing_z + 0.08f}));
      }
    }
  } else {  // a propeller at the nose, or one on each wing of a twin
    int prop = b.detail("propeller", b.color(Finish::dark));  // blades thinner than the grid resolves
    bool twin = r.chance(0.35);
    float blade = r.uniform(0.08f, 0.14f);
    auto add_propeller = [&](vec3 hub) {
      b.add(engines, ellipsoid(hub, vec3(b.radius(radius * 0.35f), b.radius(radius * 0.35f), b.radius(radius * 0.5f)), 12, 6));
      int blades = r.range(2, 3);
      for (int i = 0; i < blades; ++i) {
        float a = 2 * kPi * float(i) / float(blades) + 0.4f;
        vec3 dir(std::cos(a), std::sin(a), 0);
        b.add(prop, beam(hub + vec3(0, 0, radius * 0.2f), hub + vec3(0, 0, radius * 0.2f) + dir * blade, 0.025f, 0.008f));
      }
    };
    if (twin) {
      for (float sx : {-1.0f, 1.0f}) {
        float x = sx * span * 0.35f;
        auto [le, chord] = wing_at(std::fabs(x));
        vec3 front(x, le.y, le.z + 0.05f);
        b.add(engines, frustum(front, front - vec3(0, 0, chord * 1.1f + 0.05f), b.radius(radius * 0.5f), b.radius(radius * 0.3f), 12));
        add_propeller(front);
      }
    } else {
      add_propeller({0, -0.2f * radius, 0.5f});
    }
    b.add(glass, ellipsoid({0, radius * 0.6f, 0.5f - nose_len - 0.06f}, {radius * 0.7f, radius * 0.55f, 0.08f}, 14, 8));
  }

  if (r.chance(0.35)) {  // landing gear: struts and wheels under the nose and the wings
    int gear = b.material("gear", Finish::dark);
    float wheel = b.radius(r.uniform(0.015f, 0.03f)), strut = b.radius(0.008f), gear_w = b.thick(0.012f), drop = b.thick(r.uniform(0.04f, 0.08f));
    auto leg = [&](vec3 top) {
      vec3 foot = top - vec3(0, drop, 0);
      b.add(gear, cylinder(top, foot, strut, 8));
      b.add(gear, transformed(cylinder({0, -gear_w / 2, 0}, {0, gear_w / 2, 0}, wheel, 12), glm::translate(glm::mat4(1.0f), foot) * glm::rotate(glm::mat4(1.0f), kPi / 2, vec3(0, 0, 1))));
    };
    leg({0, -radius * 0.8f, 0.5f - nose_len - 0.03f});
    for (float sx : {-1.0f, 1.0f}) leg({sx * radius * 1.2f, wing_y - radius * 0.3f, wing_z - root_chord * 0.5f});
  }
}

void build_car(ShapeBuilder& b) {
  ShapeRng& r = b.rng;
  if (r.chance(0.15)) {
    build_race_car(b);
    return;
  }
  int kind = r.pick(6);  // sedan, hatchback, suv, van, pickup, sports
  enum { sedan, hatchback, suv, van, pickup, sports };
  float width = kind == suv || kind == van ? r.uniform(0.4f, 0.5f) : r.uniform(0.36f, 0.46f);
  float wheel = kind == suv || kind == pickup ? r.uniform(0.1f, 0.13f) : kind == sports ? r.uniform(0.07f, 0.09f) : r.uniform(0.08f, 0.1f);
  float clearance = wheel * (kind == suv || kind == pickup ? r.uniform(0.7f, 1.0f) : r.uniform(0.4f, 0.7f));
  float body_h = kind == sports ? r.uniform(0.1f, 0.13f) : kind == sedan || kind == hatchback ? r.uniform(0.13f, 0.17f) : r.uniform(0.17f, 0.23f);
  float belt = clearance + body_h, nose = clearance + body_h * r.uniform(0.5f, 0.8f);
  float nose_dz = r.uniform(0.03f, 0.1f), tail_dz = r.uniform(0.02f, 0.06f), tail_drop = body_h * r.uniform(0.0f, 0.3f);

  // The greenhouse: its base from z_rb to z_fb, its roof from z_rr to z_rf, cabin_h tall.
  float hood, trunk, cabin_h, windshield, rear_slope;
  switch (kind) {
    case sedan: hood = r.uniform(0.28f, 0.38f), trunk = r.uniform(0.15f, 0.25f), cabin_h = r.uniform(0.1f, 0.14f), windshield = r.uniform(0.12f, 0.2f), rear_slope = r.uniform(0.08f, 0.15f); break;
    case hatchback: hood = r.uniform(0.2f, 0.3f), trunk = r.uniform(0.02f, 0.06f), cabin_h = r.uniform(0.11f, 0.15f), windshield = r.uniform(0.12f, 0.18f), rear_slope = r.uniform(0.03f, 0.08f); break;
    case suv: hood = r.uniform(0.2f, 0.28f), trunk = r.uniform(0.02f, 0.05f), cabin_h = r.uniform(0.13f, 0.18f), windshield = r.uniform(0.08f, 0.14f), rear_slope = r.uniform(0.01f, 0.04f); break;
    case van: hood = r.uniform(0.05f, 0.15f), trunk = 0.01f, cabin_h = r.uniform(0.18f, 0.25f), windshield = r.uniform(0.05f, 0.15f), rear_slope = 0.01f; break;
    case pickup: hood = r.uniform(0.22f, 0.3f), trunk = r.uniform(0.35f, 0.45f), cabin_h = r.uniform(0.12f, 0.16f), windshield = r.uniform(0.08f, 0.14f), rear_slope = 0.01f; break;
    default: hood = r.uniform(0.3f, 0.4f), trunk = r.uniform(0.12f, 0.2f), cabin_h = r.uniform(0.07f, 0.1f), windshield = r.uniform(0.15f, 0.22f), rear_slope = r.uniform(0.15f, 0.25f); break;
  }
  float z_fb = 0.5f - hood, z_rb = -0.5f + trunk, roof = belt + cabin_h;
  float z_rf = z_fb - windshield, z_rr = z_rb + rear_slope;
  if (z_rf - z_rr < 0.08f) z_rr = z_rf - 0.08f;
  float cabin_w = width * r.uniform(0.8f, 0.92f);

  int paint = b.material("paint", r.chance(0.7) ? Finish::vivid : Finish::plastic, 0.12);
  int glass = b.detail("glass", b.color(Finish::glass));
  int tyres = b.material("tyres", b.color(Finish::dark));
  int hubs = b.detail("hubs", b.color(Finish::metal));
  int lights = b.detail("lights", glm::vec3(1.0f, 0.95f, 0.75f));
  int tail = b.detail("taillights", glm::vec3(0.8f, 0.05f, 0.05f));

  b.add(paint, side_prism({{-0.5f, clearance}, {0.5f, clearance}, {0.5f, nose}, {0.5f - nose_dz, belt}, {-0.5f + tail_dz, belt}, {-0.5f, belt - tail_drop}}, -width / 2, width / 2));
  b.add(paint, side_prism({{z_rb, belt - 0.01f}, {z_fb, belt - 0.01f}, {z_rf, roof}, {z_rr, roof}}, -cabin_w / 2, cabin_w / 2));

  // Windows: the side glass inset in the greenhouse outline, the windscreens along its slopes.
  auto front_at = [&](float y) { return z_fb + (z_rf - z_fb) * (y - belt) / cabin_h; };
  auto rear_at = [&](float y) { return z_rb + (z_rr - z_rb) * (y - belt) / cabin_h; };
  float lo = belt + 0.015f, hi = roof - 0.012f, m = 0.012f;
  b.add(glass, side_prism({{rear_at(lo) + m, lo}, {front_at(lo) - m, lo}, {front_at(hi) - m, hi}, {rear_at(hi) + m, hi}}, -cabin_w / 2 - 0.004f, cabin_w / 2 + 0.004f));
  b.add(glass, side_prism({{front_at(lo) - 0.01f, lo}, {front_at(lo) + 0.004f, lo}, {front_at(hi) + 0.004f, hi}, {front_at(hi) - 0.01f, hi}}, -cabin_w / 2 + 0.015f, cabin_w / 2 - 0.015f));
  b.add(glass, side_prism({{rear_at(lo) - 0.004f, lo}, {rear_at(lo) + 0.01f, lo}, {rear_at(hi) + 0.01f, hi}, {rear_at(hi) - 0.004f, hi}}, -cabin_w / 2 + 0.015f, cabin_w / 2 - 0.015f));

  // Wheels: a tyre with rounded shoulders and a hub, on two axles (three on a long pickup).
  float tyre_w = b.thick(r.uniform(0.06f, 0.1f)), out = r.uniform(-0.01f, 0.01f);
  std::vector<float> axles = {0.5f - r.uniform(0.13f, 0.2f), -0.5f + r.uniform(0.13f, 0.2f)};
  if (kind == pickup && r.chance(0.3)) axles.push_back(axles[1] + wheel * 2.2f);
  Mesh tyre = tyre_mesh(wheel, tyre_w);
  Mesh hub = cylinder({0, -tyre_w / 2 - 0.004f, 0}, {0, tyre_w / 2 + 0.004f, 0}, wheel * 0.6f, 14);
  for (float z : axles)
    for (float sx : {-1.0f, 1.0f}) {
      glm::mat4 place = on_axle({sx * (width / 2 - tyre_w / 2 + out), wheel, z});
      b.add(tyres, transformed(tyre, place));
      b.add(hubs, transformed(hub, place));
    }

  for (float sx : {-1.0f, 1.0f}) {  // head- and tail-lights
    float x = sx * width * r.uniform(0.28f, 0.38f), half = width * 0.1f;
    b.add(lights, box({x - half, nose - 0.035f, 0.49f}, {x + half, nose - 0.01f, 0.506f}));
    b.add(tail, box({x - half, belt - tail_drop - 0.035f, -0.506f}, {x + half, belt - tail_drop - 0.01f, -0.49f}));
  }
  if (r.chance(0.5)) {  // bumpers
    int bumper = r.chance(0.5) ? paint : b.material("bumpers", b.color(Finish::dark));
    float h = b.thick(0.035f), d = b.thick(0.025f);
    for (float end : {0.5f, -0.5f}) b.add(bumper, box({-width * 0.49f, clearance - 0.005f, end - d / 2}, {width * 0.49f, clearance + h, end + d / 2}));
  }
  if ((kind == suv || kind == van) && r.chance(0.4))  // a spare wheel on the back
    b.add(tyres, transformed(tyre, glm::translate(glm::mat4(1.0f), {0, clearance + body_h * 0.55f, -0.5f - tyre_w / 2 + 0.01f}) * glm::rotate(glm::mat4(1.0f), kPi / 2, vec3(1, 0, 0))));
  if ((kind == suv || kind == pickup) && r.chance(0.4)) {  // side steps between the wheels
    int steps = b.material("steps", b.color(Finish::dark));
    float t = b.thick(0.02f), reach = b.thick(0.03f);
    for (float sx : {-1.0f, 1.0f}) b.add(steps, box({sx > 0 ? width / 2 - 0.01f : -width / 2 - reach, clearance - 0.01f, axles[1] + wheel + 0.02f}, {sx > 0 ? width / 2 + reach : -width / 2 + 0.01f, clearance - 0.01f + t, axles[0] - wheel - 0.02f}));
  }
  if (kind != pickup && kind != sports && z_rf - z_rr - 0.06f > b.min_thickness() && r.chance(0.15)) {  // a roof box
    int roof_box = b.material("roof_box", Finish::plastic);
    b.add(roof_box, slab(rounded_rect({-cabin_w * 0.35f, z_rr + 0.03f}, {cabin_w * 0.35f, z_rf - 0.03f}, 0.03f), roof - 0.005f, roof + b.thick(0.04f)));
  } else if (r.chance(0.1)) {  // a light bar
    int red = b.material("light_bar_red", glm::vec3(0.9f, 0.05f, 0.05f)), blue = b.material("light_bar_blue", glm::vec3(0.05f, 0.1f, 0.9f));
    float mid = 0.5f * (z_rr + z_rf), t = b.thick(0.03f);
    b.add(red, box({-cabin_w * 0.35f, roof - 0.005f, mid - t / 2}, {0.0f, roof + t, mid + t / 2}));
    b.add(blue, box({0.0f, roof - 0.005f, mid - t / 2}, {cabin_w * 0.35f, roof + t, mid + t / 2}));
  }
  int exhaust = b.detail("exhaust", b.color(Finish::metal));
  int pipes = r.range(1, 2);
  for (int i = 0; i < pipes; ++i) {
    float x = (i == 0 ? 1.0f : -1.0f) * width * 0.3f;
    b.add(exhaust, cylinder({x, clearance + 0.012f, -0.5f + 0.03f}, {x, clearance + 0.012f, -0.5f - 0.02f}, 0.012f, 10));
  }
  if (kind == pickup) {  // the bed's walls and tailgate
    float wall = b.thick(0.02f), wall_h = b.thick(r.uniform(0.05f, 0.08f)) - 0.01f, bed_front = z_rb - 0.01f;
    for (float sx : {-1.0f, 1.0f}) b.add(paint, box({sx > 0 ? width / 2 - wall : -width / 2, belt - 0.01f, -0.5f + tail_dz}, {sx > 0 ? width / 2 : -width / 2 + wall, belt + wall_h, bed_front}));
    b.add(paint, box({-width / 2, belt - 0.01f, -0.5f + tail_dz}, {width / 2, belt + wall_h, -0.5f + tail_dz + wall}));
  }
  if ((kind == sedan || kind == hatchback || kind == sports) && r.chance(0.3)) {  // a rear spoiler on two struts
    float lift = b.thick(r.uniform(0.03f, 0.06f)), t = b.thick(0.015f), strut = b.thick(0.015f);
    float z0 = kind == hatchback ? z_rr - 0.06f : -0.5f + tail_dz, y0 = kind == hatchback ? roof : belt;
    b.add(paint, box({-width * 0.45f, y0 + lift, z0}, {width * 0.45f, y0 + lift + t, z0 + 0.07f}));
    for (float sx : {-1.0f, 1.0f}) b.add(paint, box({sx * width * 0.3f - strut / 2, y0 - 0.01f, z0 + 0.02f}, {sx * width * 0.3f + strut / 2, y0 + lift + 0.005f, z0 + 0.02f + strut}));
  }
  if ((kind == suv || kind == van) && r.chance(0.4)) {  // roof rails
    int rails = b.material("rails", b.color(Finish::metal));
    float t = b.thick(0.015f);
    for (float sx : {-1.0f, 1.0f}) b.add(rails, box({sx * cabin_w * 0.4f - t / 2, roof - 0.005f, z_rr + 0.02f}, {sx * cabin_w * 0.4f + t / 2, roof + t, z_rf - 0.02f}));
  }
}

}  // namespace nvs::data
