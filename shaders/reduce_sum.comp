#version 450
#extension GL_GOOGLE_include_directive : require
// One level of a sum reduction: out[i] = sum of in[i * chunk .. i * chunk + chunk) (or of their
// squares), summed in
// a fixed order, so the result is the same on every run and device. The host repeats levels
// until one value is left.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool SQUARE = false;  // sum the squares (a first level only)
layout(binding = 0) readonly buffer In { float src[]; };
layout(binding = 1) writeonly buffer Out { float dst[]; };
layout(push_constant) uniform Push { uint n, chunk, src_off, dst_off; } p;
void main() {
  uint i = flat_index();
  if (i * p.chunk >= p.n) return;
  uint begin = p.src_off + i * p.chunk;
  uint end = p.src_off + min(i * p.chunk + p.chunk, p.n);
  // Four partial sums break the add dependency chain and shorten the rounding paths.
  vec4 s = vec4(0);
  uint j = begin;
  for (; j + 4 <= end; j += 4) {
    const vec4 v = vec4(src[j], src[j + 1], src[j + 2], src[j + 3]);
    s += SQUARE ? v * v : v;
  }
  float t = (s.x + s.y) + (s.z + s.w);
  for (; j < end; ++j) t += SQUARE ? src[j] * src[j] : src[j];
  dst[p.dst_off + i] = t;
}
