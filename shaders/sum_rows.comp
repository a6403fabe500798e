#version 450
#extension GL_GOOGLE_include_directive : require
// dst[i] = sum over r of src[r * n + i] (+ beta * dst[i]), rows summed in order: the
// reduction of split-K partial results and of per-batch partial sums.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(binding = 0) readonly buffer Src { float src[]; };
layout(binding = 1) buffer Dst { float dst[]; };
layout(push_constant) uniform Push { int n, rows; float beta; int src_off, dst_off; } p;
void main() {
  const int i = int(flat_index());
  if (i >= p.n) return;
  float s = 0.0;
  for (int r = 0; r < p.rows; ++r) s += src[p.src_off + r * p.n + i];
  dst[p.dst_off + i] = s + (p.beta == 0.0 ? 0.0 : p.beta * dst[p.dst_off + i]);
}
