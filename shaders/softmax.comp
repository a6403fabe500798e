#version 450
#extension GL_GOOGLE_include_directive : require
// Softmax over the middle axis of an outer x axis x inner tensor, one invocation per
// (outer, inner) line: the maximum is subtracted first (stable). Backward:
// gx = y (gy - sum(gy y)) along the axis.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool BACKWARD = false;
layout(binding = 0) readonly buffer A { float a[]; };   // forward: x; backward: y
layout(binding = 1) readonly buffer G { float g[]; };   // backward: gy
layout(binding = 2) writeonly buffer O { float o[]; };
layout(push_constant) uniform Push {
  uvec2 div_inner;  // fast_div() by inner: a division per line was the pass's cost on CPU devices
  int outer, axis, inner, a_off, g_off, o_off;
} p;
void main() {
  const int line = int(flat_index());
  if (line >= p.outer * p.inner) return;
  const int q = int(fast_div(uint(line), p.div_inner));
  const int base = q * p.axis * p.inner + (line - q * p.inner);
  if (!BACKWARD) {
    float m = -1.0 / 0.0;
    for (int j = 0; j < p.axis; ++j) m = max(m, a[p.a_off + base + j * p.inner]);
    float s = 0.0;
    for (int j = 0; j < p.axis; ++j) s += exp(a[p.a_off + base + j * p.inner] - m);
    const float inv = 1.0 / s;
    for (int j = 0; j < p.axis; ++j) o[p.o_off + base + j * p.inner] = exp(a[p.a_off + base + j * p.inner] - m) * inv;
    return;
  }
  float dot = 0.0;
  for (int j = 0; j < p.axis; ++j) dot += a[p.a_off + base + j * p.inner] * g[p.g_off + base + j * p.inner];
  for (int j = 0; j < p.axis; ++j) {
    const int k = base + j * p.inner;
    o[p.o_off + k] = a[p.a_off + k] * (g[p.g_off + k] - dot);
  }
}
