#version 450
#extension GL_GOOGLE_include_directive : require
// Activations, one pass over memory: forward out = scale * act(a); backward out = g *
// act'(a) with a the saved output (input for clamp). ACT as in activation.glsl.
#include "common.glsl"
#include "activation.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int ACT = 0;
layout(constant_id = 2) const bool BACKWARD = false;
layout(binding = 0) readonly buffer A { float a[]; };
layout(binding = 1) readonly buffer G { float g[]; };
layout(binding = 2) writeonly buffer Out { float o[]; };
layout(push_constant) uniform Push { int n; float param, scale; int a_off, g_off, o_off; } p;
void main() {
  const int i = int(flat_index());
  if (i >= p.n) return;
  const float v = a[p.a_off + i];
  o[p.o_off + i] = BACKWARD ? g[p.g_off + i] * act_grad(ACT, v, p.param) : p.scale * act(ACT, v, p.param);
}
