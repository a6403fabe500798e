#version 450
#extension GL_GOOGLE_include_directive : require
// Binary element-wise ops, one shader, the op chosen by a specialization constant:
//   OP 0: z = a * x + b * y   (add, axpy with z aliasing y, scaled sums)
//   OP 1: z = a * x * y       (mul)
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int OP = 0;
// VEC4: four elements per invocation, x and y read through RGBA32F texel views and z written
// through a vec4 view (when kernels::vec4_fits(); llvmpipe moves storage data lane by lane).
layout(constant_id = 2) const bool VEC4 = false;
layout(binding = 0) readonly buffer X { float x[]; };
layout(binding = 1) readonly buffer Y { float y[]; };
layout(binding = 2) writeonly buffer Z { float z[]; };
layout(binding = 2) writeonly buffer Z4 { vec4 z4[]; };
layout(binding = 3) uniform samplerBuffer x4;
layout(binding = 4) uniform samplerBuffer y4;
layout(push_constant) uniform Push { uint n; float a, b; uint xo, yo, zo; } p;  // elements, or vec4s with VEC4
void main() {
  uint i = flat_index();
  if (i >= p.n) return;
  if (VEC4) {
    const vec4 xv = texelFetch(x4, int(p.xo + i)), yv = texelFetch(y4, int(p.yo + i));
    z4[p.zo + i] = OP == 0 ? fma(vec4(p.a), xv, p.b * yv) : p.a * xv * yv;
    return;
  }
  float xv = x[p.xo + i], yv = y[p.yo + i];
  z[p.zo + i] = OP == 0 ? fma(p.a, xv, p.b * yv) : p.a * xv * yv;
}
