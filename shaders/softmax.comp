#version 450
#extension GL_GOOGLE_include_directive : require
// Softmax over the middle axis of an outer x axis x inner tensor, one invocation per
// (outer, inner) line: the maximum is subtracted first (stable). Backward:
// gx = y (gy - sum(gy y)) along the axis.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool BACKWARD = false;
// VEC4: each invocation takes four neighbouring lines, reading through RGBA32F texel views of
// a and g and writing through a vec4 view of o (inner a multiple of 4: kernels::vec4_fits());
// `inner` and the offsets are then in vec4s (a's and g's in their texel views).
layout(constant_id = 2) const bool VEC4 = false;
// LEN: the axis length when it is small (kernels/softmax.cpp), 0 for any length. With the trip
// counts known the loops unroll, and the compiler can keep each element's load and exp from
// the first loop that needs them though the code reads them in every loop (2.2-2.5x faster on
// lavapipe, bench/RESULTS.md).
layout(constant_id = 3) const int LEN = 0;
layout(binding = 0) readonly buffer A { float a[]; };   // forward: x; backward: y
layout(binding = 1) readonly buffer G { float g[]; };   // backward: gy
layout(binding = 2) writeonly buffer O { float o[]; };
layout(binding = 2) writeonly buffer O4 { vec4 o4[]; };
layout(binding = 3) uniform samplerBuffer a4;
layout(binding = 4) uniform samplerBuffer g4;
layout(push_constant) uniform Push {
  uvec2 div_inner;  // fast_div() by inner: a division per line was the pass's cost on CPU devices
  int outer, axis, inner, a_off, g_off, o_off;
} p;

vec4 load_a(int k) { return VEC4 ? texelFetch(a4, p.a_off + k) : vec4(a[p.a_off + k]); }
vec4 load_g(int k) { return VEC4 ? texelFetch(g4, p.g_off + k) : vec4(g[p.g_off + k]); }
void store(int k, vec4 v) {
  if (VEC4) o4[p.o_off + k] = v;
  else o[p.o_off + k] = v.x;
}

void main() {
  const int line = int(flat_index());
  if (line >= p.outer * p.inner) return;
  const int q = int(fast_div(uint(line), p.div_inner));
  const int base = q * p.axis * p.inner + (line - q * p.inner);
  const int len = LEN > 0 ? LEN : p.axis;
  if (!BACKWARD) {
    vec4 m = vec4(-1.0 / 0.0);
    [[unroll]] for (int j = 0; j < len; ++j) m = max(m, load_a(base + j * p.inner));
    vec4 s = vec4(0.0);
    [[unroll]] for (int j = 0; j < len; ++j) s += exp(load_a(base + j * p.inner) - m);
    const vec4 inv = 1.0 / s;
    [[unroll]] for (int j = 0; j < len; ++j) store(base + j * p.inner, exp(load_a(base + j * p.inner) - m) * inv);
    return;
  }
  vec4 dot = vec4(0.0);
  [[unroll]] for (int j = 0; j < len; ++j) dot += load_a(base + j * p.inner) * load_g(base + j * p.inner);
  [[unroll]] for (int j = 0; j < len; ++j) {
    const int k = base + j * p.inner;
    store(k, load_a(k) * (load_g(k) - dot));
  }
}
