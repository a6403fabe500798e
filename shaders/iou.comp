#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
// IoU counts for evaluation, one workgroup per sample and up to 8 thresholds at once: a voxel
// is predicted at threshold th when pred >= th (as Pix2Vox), occupied when target > 0.5.
// inter[b][j] and uni[b][j] are counts (exact in float up to 2^24 voxels).
// T, the number of thresholds, is specialised so that the per-threshold counters stay in
// registers (a runtime bound makes llvmpipe index them in memory); VEC4 reads four voxels per
// lane through RGBA32F texel views of the same buffers (when kernels::vec4_fits()).
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int T = 1;
layout(constant_id = 2) const bool VEC4 = false;
layout(binding = 0) readonly buffer Pred { float pred[]; };
layout(binding = 1) readonly buffer Target { float target[]; };
layout(binding = 2) writeonly buffer Counts { float counts[]; };  // B x 2 x T: intersections, unions
layout(binding = 3) uniform samplerBuffer pred4;
layout(binding = 4) uniform samplerBuffer target4;
layout(push_constant) uniform Push { int N; int pred_off, target_off, counts_off; float th[8]; } p;  // N and the pred, target offsets in vec4s when VEC4
const int L = int(gl_WorkGroupSize.x);
shared uint partial[L][2 * T];  // per subgroup (WORKGROUP_SUM)

void main() {
  const int b = int(gl_WorkGroupID.x), lane = int(gl_LocalInvocationID.x);
  // Counted per component, summed across them once at the end.
  uvec4 inter[T], uni[T];
  [[unroll]] for (int j = 0; j < T; ++j) inter[j] = uvec4(0), uni[j] = uvec4(0);
  uvec4 counted = uvec4(1, 0, 0, 0);  // the scalar path loads one voxel into every component
  if (VEC4) counted = uvec4(1);
  for (int n = lane; n < p.N; n += L) {
    const vec4 pv = VEC4 ? texelFetch(pred4, p.pred_off + b * p.N + n) : vec4(pred[p.pred_off + b * p.N + n]);
    const bvec4 occ = greaterThan(VEC4 ? texelFetch(target4, p.target_off + b * p.N + n) : vec4(target[p.target_off + b * p.N + n]), vec4(0.5));
    [[unroll]] for (int j = 0; j < T; ++j) {
      const bvec4 on = greaterThanEqual(pv, vec4(p.th[j]));
      inter[j] += uvec4(on) & uvec4(occ);
      uni[j] += uvec4(on) | uvec4(occ);
    }
  }
  uint sums[2 * T];  // intersections, then unions
  [[unroll]] for (int j = 0; j < T; ++j) {
    const uvec4 i4 = inter[j] * counted, u4 = uni[j] * counted;
    sums[j] = i4.x + i4.y + i4.z + i4.w;
    sums[T + j] = u4.x + u4.y + u4.z + u4.w;
  }
  WORKGROUP_SUM(sums, 2 * T, partial);
  if (lane == 0)
    [[unroll]] for (int j = 0; j < T; ++j) {
      counts[p.counts_off + (b * 2) * T + j] = float(sums[j]);
      counts[p.counts_off + (b * 2 + 1) * T + j] = float(sums[T + j]);
    }
}
