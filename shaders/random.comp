#version 450
#extension GL_GOOGLE_include_directive : require
// Random fill from Philox4x32-10: element i takes word i % 4 of the block for counter
// (i / 4, stream, 0, 0) under key (seed_lo, seed_hi).
//   DIST 0: uniform in [a, b);  DIST 1: normal(a, b) by Box-Muller on words (2j, 2j + 1).
// An invocation computes block q and stores its four elements 4q .. 4q + 3 (an invocation per
// element computed every block four times): VEC4 as one vec4 store where the fill starts on
// a vec4 and is whole vec4s, else element by element up to n.
#include "common.glsl"
#include "philox.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int DIST = 0;
layout(constant_id = 2) const bool VEC4 = false;
layout(binding = 0) writeonly buffer Out { float o[]; };
layout(binding = 0) writeonly buffer Out4 { vec4 o4[]; };
layout(push_constant) uniform Push { int n; uint seed_lo, seed_hi, stream; float a, b; int o_off; } p;
void main() {
  const int q = int(flat_index());
  if (4 * q >= p.n) return;
  const uvec4 r = philox4x32(uvec4(uint(q), p.stream, 0u, 0u), uvec2(p.seed_lo, p.seed_hi));
  vec4 v;
  if (DIST == 0) {
    [[unroll]] for (int w = 0; w < 4; ++w) v[w] = p.a + (p.b - p.a) * (u01(r[w]) - 1.0 / 16777216.0);
  } else {
    [[unroll]] for (int j = 0; j < 2; ++j) {
      const float radius = sqrt(-2.0 * log(u01(r[2 * j]))), angle = 6.283185307179586 * u01(r[2 * j + 1]);
      v[2 * j] = p.a + p.b * radius * cos(angle);
      v[2 * j + 1] = p.a + p.b * radius * sin(angle);
    }
  }
  if (VEC4) {
    o4[p.o_off / 4 + q] = v;
    return;
  }
  [[unroll]] for (int w = 0; w < 4; ++w)
    if (4 * q + w < p.n) o[p.o_off + 4 * q + w] = v[w];
}
