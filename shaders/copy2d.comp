#version 450
#extension GL_GOOGLE_include_directive : require
// A rows x cols block: dst[r * dst_ld + dst_off + c] = src[r * src_ld + src_off + c] where
// r < src_rows and c < src_cols, else `pad`. Serves copies, slices, concatenation and the
// zero padding that puts GEMM operands on 16-byte rows.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(binding = 0) readonly buffer Src { float src[]; };
layout(binding = 1) writeonly buffer Dst { float dst[]; };
layout(push_constant) uniform Push {
  uint rows, cols, src_rows, src_cols, src_ld, dst_ld, src_off, dst_off;
  float pad;
} p;
void main() {
  uint i = flat_index();
  if (i >= p.rows * p.cols) return;
  uint r = i / p.cols, c = i % p.cols;
  dst[r * p.dst_ld + p.dst_off + c] = (r < p.src_rows && c < p.src_cols) ? src[r * p.src_ld + p.src_off + c] : p.pad;
}
