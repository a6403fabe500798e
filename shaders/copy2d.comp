#version 450
#extension GL_GOOGLE_include_directive : require
// A rows x cols block: dst[r * dst_ld + dst_off + c] = src[r * src_ld + src_off + c] where
// r < src_rows and c < src_cols, else `pad`. Serves copies, slices, concatenation and the
// zero padding that puts GEMM operands on 16-byte rows.
#include "common.glsl"
layout(local_size_x_id = 0) in;
// VEC4: four elements per invocation (every size and offset above in vec4s), src read through
// an RGBA32F texel view and dst written through a vec4 view (llvmpipe moves storage data lane
// by lane).
layout(constant_id = 1) const bool VEC4 = false;
layout(binding = 0) readonly buffer Src { float src[]; };
layout(binding = 1) writeonly buffer Dst { float dst[]; };
layout(binding = 1) writeonly buffer Dst4 { vec4 dst4[]; };
layout(binding = 2) uniform samplerBuffer src4;
layout(push_constant) uniform Push {
  uvec2 div_cols;  // fast_div() by cols: CPU devices divide lane by lane
  uint rows, cols, src_rows, src_cols, src_ld, dst_ld, src_off, dst_off;
  float pad;
} p;
void main() {
  uint i = flat_index();
  if (i >= p.rows * p.cols) return;
  const uint r = fast_div(i, p.div_cols), c = i - r * p.cols;
  const bool inside = r < p.src_rows && c < p.src_cols;
  if (VEC4) dst4[r * p.dst_ld + p.dst_off + c] = inside ? texelFetch(src4, int(r * p.src_ld + p.src_off + c)) : vec4(p.pad);
  else dst[r * p.dst_ld + p.dst_off + c] = inside ? src[r * p.src_ld + p.src_off + c] : p.pad;
}
