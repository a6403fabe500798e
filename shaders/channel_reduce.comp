#version 450
#extension GL_GOOGLE_include_directive : require
// Per-channel sums over batch and space of NC(S) tensors, one workgroup per channel, in a fixed
// order (the same result on every run), channel_sums.glsl's MODE:
//   MODE 0: s0[c] = sum a                              (bias gradients, means)
//   MODE 1: s0[c] = mean, s1[c] = biased variance       (batch-norm statistics, one pass;
//           `scale` is 1 / count)
//   MODE 2: s0[c] = sum b, s1[c] = sum b (a - mean[c]) (batch-norm backward: a = x, b = dy,
//           with ACT multiplied by act'(y) first)
// Each result is scaled by `scale` and added to beta times what is there.
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "common.glsl"
#include "activation.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;
// VEC4: a, b and y read through RGBA32F texel views (when kernels::vec4_fits()).
layout(constant_id = 2) const bool VEC4 = false;
layout(constant_id = 3) const int ACT = 0;
#include "channel_sums.glsl"
layout(binding = 6) readonly buffer Mean { float mean[]; };
layout(binding = 7) buffer S0 { float s0[]; };
layout(binding = 8) buffer S1 { float s1[]; };
layout(push_constant) uniform Push {
  ChannelSpan span;
  float scale, beta;
  int mean_off, s0_off, s1_off;
} p;
const int L = int(gl_WorkGroupSize.x);
shared float partial[L][2];  // per subgroup (WORKGROUP_SUM)

void main() {
  const int c = int(gl_WorkGroupID.x), lane = int(gl_LocalInvocationID.x);
  const float m = MODE == 0 ? 0.0 : MODE == 1 ? a[p.span.a_off + c * p.span.spatial] : mean[p.mean_off + c];
  const vec2 share = channel_sums(MODE, p.span, c, lane, L, m);
  float sums[2] = float[2](share.x, share.y);
  WORKGROUP_SUM(sums, 2, partial);
  if (lane == 0) {
    const vec2 t = vec2(sums[0], sums[1]) * p.scale;
    if (MODE == 1) {
      const vec2 moments = channel_moments(t, m);
      s0[p.s0_off + c] = moments.x;
      s1[p.s1_off + c] = moments.y;
      return;
    }
    s0[p.s0_off + c] = t.x + (p.beta == 0.0 ? 0.0 : p.beta * s0[p.s0_off + c]);
    if (MODE == 2) s1[p.s1_off + c] = t.y + (p.beta == 0.0 ? 0.0 : p.beta * s1[p.s1_off + c]);
  }
}
