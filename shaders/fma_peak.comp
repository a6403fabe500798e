#version 450
#extension GL_GOOGLE_include_directive : require
// Independent FMA chains and nothing else: the device's arithmetic ceiling for nvs-bench.
// FLOPs per invocation: ITERS * CHAINS * 4 lanes * 2.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int ITERS = 4096;
const int CHAINS = 8;
layout(binding = 0) writeonly buffer Out { float dst[]; };
layout(push_constant) uniform Push { float a, b; } p;
void main() {
  vec4 x[CHAINS];
  [[unroll]] for (int c = 0; c < CHAINS; ++c) x[c] = vec4(float(gl_GlobalInvocationID.x + c));
  const vec4 a = vec4(p.a), b = vec4(p.b);
  for (int i = 0; i < ITERS; ++i) {
    [[unroll]] for (int c = 0; c < CHAINS; ++c) x[c] = fma(x[c], a, b);
  }
  vec4 s = vec4(0);
  [[unroll]] for (int c = 0; c < CHAINS; ++c) s += x[c];
  dst[flat_index()] = s.x + s.y + s.z + s.w;
}
