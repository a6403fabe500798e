#version 450
#extension GL_GOOGLE_include_directive : require
// dst[i] = src[index[i]], or 0 where index[i] < 0: rearranges weights for the implicit GEMM
// (flipped, transposed or split by stride phase) from a table made once per layer shape. Four
// elements per invocation (n, index_off and dst_off in fours: the tables' rows are whole
// vec4s): their indices one ivec4 load and the results one vec4 store, a quarter of the
// lane-by-lane storage accesses of one element per invocation.
#include "common.glsl"
layout(local_size_x_id = 0) in;
// TEXEL: src read through an R32F texel view (llvmpipe fetches texels for all lanes at once;
// storage loads go lane by lane), unless the view would exceed maxTexelBufferElements.
layout(constant_id = 1) const bool TEXEL = false;
layout(binding = 0) readonly buffer Src { float src[]; };
layout(binding = 1) readonly buffer Index { ivec4 index[]; };
layout(binding = 2) writeonly buffer Dst { vec4 dst[]; };
layout(binding = 3) uniform samplerBuffer src_texels;
layout(push_constant) uniform Push { int n, src_off, index_off, dst_off, src_texel_off; } p;
void main() {
  const int i = int(flat_index());
  if (i >= p.n) return;
  const ivec4 j = index[p.index_off + i];
  vec4 v;
  [[unroll]] for (int c = 0; c < 4; ++c) {
    const int at = max(j[c], 0);  // loaded, then selected: cheaper than a branch per lane
    const float t = TEXEL ? texelFetch(src_texels, p.src_texel_off + at).x : src[p.src_off + at];
    v[c] = j[c] < 0 ? 0.0 : t;
  }
  dst[p.dst_off + i] = v;
}
