#version 450
#extension GL_GOOGLE_include_directive : require
// Binary element-wise ops, one shader, the op chosen by a specialization constant:
//   OP 0: z = a * x + b * y   (add, axpy with z aliasing y, scaled sums)
//   OP 1: z = a * x * y       (mul)
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int OP = 0;
layout(binding = 0) readonly buffer X { float x[]; };
layout(binding = 1) readonly buffer Y { float y[]; };
layout(binding = 2) writeonly buffer Z { float z[]; };
layout(push_constant) uniform Push { uint n; float a, b; uint xo, yo, zo; } p;  // element offsets
void main() {
  uint i = flat_index();
  if (i >= p.n) return;
  float xv = x[p.xo + i], yv = y[p.yo + i];
  z[p.zo + i] = OP == 0 ? fma(p.a, xv, p.b * yv) : p.a * xv * yv;
}
