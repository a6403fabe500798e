#version 450
#extension GL_GOOGLE_include_directive : require
// Activations, one pass over memory: forward out = scale * act(a); backward out = g *
// act'(a) with a the saved output (input for clamp). ACT as in activation.glsl.
#include "common.glsl"
#include "activation.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int ACT = 0;
layout(constant_id = 2) const bool BACKWARD = false;
// VEC4: four elements per invocation, read through RGBA32F texel views of a and g and written
// through a vec4 view of out (when kernels::vec4_fits(), which says why).
layout(constant_id = 3) const bool VEC4 = false;
layout(binding = 0) readonly buffer A { float a[]; };
layout(binding = 1) readonly buffer G { float g[]; };
layout(binding = 2) writeonly buffer Out { float o[]; };
layout(binding = 2) writeonly buffer Out4 { vec4 o4[]; };
layout(binding = 3) uniform samplerBuffer a4;
layout(binding = 4) uniform samplerBuffer g4;
layout(push_constant) uniform Push { int n; float param, scale; int a_off, g_off, o_off, a4_off, g4_off; } p;  // n, o_off in vec4s when VEC4

void main() {
  const int i = int(flat_index());
  if (i >= p.n) return;
  if (VEC4) {
    const vec4 v = texelFetch(a4, p.a4_off + i);
    vec4 r;
    [[unroll]] for (int j = 0; j < 4; ++j) r[j] = BACKWARD ? act_grad(ACT, v[j], p.param) : p.scale * act(ACT, v[j], p.param);
    o4[p.o_off + i] = BACKWARD ? texelFetch(g4, p.g4_off + i) * r : r;
    return;
  }
  const float v = a[p.a_off + i];
  o[p.o_off + i] = BACKWARD ? g[p.g_off + i] * act_grad(ACT, v, p.param) : p.scale * act(ACT, v, p.param);
}
