#version 450
#extension GL_GOOGLE_include_directive : require
// dst[off + i] = value for i < n.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(binding = 0) writeonly buffer Dst { float dst[]; };
layout(push_constant) uniform Push { uint n; float value; uint off; } p;
void main() {
  uint i = flat_index();
  if (i < p.n) dst[p.off + i] = p.value;
}
