#version 450
#extension GL_GOOGLE_include_directive : require
// Random fill from Philox4x32-10: element i takes word i % 4 of the block for counter
// (i / 4, stream, 0, 0) under key (seed_lo, seed_hi).
//   DIST 0: uniform in [a, b);  DIST 1: normal(a, b) by Box-Muller on words (2j, 2j + 1).
#include "common.glsl"
#include "philox.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int DIST = 0;
layout(binding = 0) writeonly buffer Out { float o[]; };
layout(push_constant) uniform Push { int n; uint seed_lo, seed_hi, stream; float a, b; int o_off; } p;
void main() {
  const int i = int(flat_index());
  if (i >= p.n) return;
  const uvec4 r = philox4x32(uvec4(uint(i / 4), p.stream, 0u, 0u), uvec2(p.seed_lo, p.seed_hi));
  const int w = i % 4;
  float value;
  if (DIST == 0) {
    value = p.a + (p.b - p.a) * (u01(r[w]) - 1.0 / 16777216.0);
  } else {
    const int j = w / 2;
    const float radius = sqrt(-2.0 * log(u01(r[2 * j]))), angle = 6.283185307179586 * u01(r[2 * j + 1]);
    value = p.a + p.b * radius * (w % 2 == 0 ? cos(angle) : sin(angle));
  }
  o[p.o_off + i] = value;
}
