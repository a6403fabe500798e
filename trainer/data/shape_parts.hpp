#pragma once
// The primitives the procedural shapes are built from. Each returns one closed part: a triangle
// mesh whose every edge is shared by exactly two triangles (on positions: flat-shaded faces get
// their own vertices, but at bit-identical positions), counter-clockwise seen from outside, with
// outward normals and per-part texture coordinates in [0, 1] that keep the aspect ratio. The
// meshes carry no submeshes: the ShapeBuilder gives each part its material.
#include <glm/gtc/constants.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <vector>

#include "mesh.hpp"

namespace nvs::data::parts {

inline constexpr float kPi = glm::pi<float>();  // for the generators' angles

// A polygon (simple, no three consecutive points on a line, either winding) in the xy plane,
// extruded along z from z0 to z1: flat faces, caps triangulated by ear clipping.
Mesh prism(const std::vector<glm::vec2>& outline, float z0, float z1);
Mesh box(glm::vec3 lo, glm::vec3 hi);
// A prism standing on the xz plane: the outline's points are (x, z), extruded from y0 to y1.
Mesh slab(const std::vector<glm::vec2>& outline_xz, float y0, float y1);
// A prism seen from the side: the outline's points are (z, y), extruded from x0 to x1.
Mesh side_prism(const std::vector<glm::vec2>& outline_zy, float x0, float x1);
// A box from a to b with a width x height cross-section; the width runs horizontally (along x
// when the beam is vertical).
Mesh beam(glm::vec3 a, glm::vec3 b, float width, float height);

// A surface swept through closed rings of equal size; a ring of one point is an apex (allowed
// first and last only), the other ends get flat caps fanned from the ring's centroid (so end
// rings must be star-shaped about it). Smooth normals on the sweep, flat on the caps; or flat
// everywhere (each triangle its own vertices), for faceted shapes such as tapered boxes.
Mesh loft(const std::vector<std::vector<glm::vec3>>& rings, bool smooth = true);

// Circles about the segment a -> b with radius ra at a and rb at b; a zero radius is a cone tip.
Mesh frustum(glm::vec3 a, glm::vec3 b, float ra, float rb, int segments = 16);
inline Mesh cylinder(glm::vec3 a, glm::vec3 b, float r, int segments = 16) { return frustum(a, b, r, r, segments); }
// Revolves (radius, y) points, bottom to top, about the y axis through `base`.
Mesh lathe(glm::vec3 base, const std::vector<glm::vec2>& profile, int segments = 16);
Mesh ellipsoid(glm::vec3 centre, glm::vec3 radii, int segments = 16, int rings = 8);
// Cylinders between consecutive points and spheres at the inner joints: a bent rod.
Mesh rod(const std::vector<glm::vec3>& points, float radius, int segments = 12);

// Moves a part; a mirroring matrix (negative determinant) keeps the triangles outward.
void transform(Mesh& part, const glm::mat4& m);
Mesh transformed(Mesh part, const glm::mat4& m);

// Points of common outlines, counter-clockwise.
std::vector<glm::vec2> rounded_rect(glm::vec2 lo, glm::vec2 hi, float radius, int corner_points = 4);
std::vector<glm::vec3> ellipse_ring(glm::vec3 centre, glm::vec3 axis_u, glm::vec3 axis_v, int segments);

}  // namespace nvs::data::parts
