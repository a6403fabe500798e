#version 450
#extension GL_GOOGLE_include_directive : require
// Per-channel sums over batch and space of NC(S) tensors, one workgroup per channel, in a fixed
// order (the same result on every run):
//   MODE 0: s0[c] = sum a                              (bias gradients, means)
//   MODE 1: s0[c] = mean, s1[c] = biased variance       (batch-norm statistics, one pass)
//           from sums of a - a0 and (a - a0)^2, a0 the channel's first element: shifted sums
//           stay accurate when the mean is large against the spread. `scale` is 1 / count.
//   MODE 2: s0[c] = sum b, s1[c] = sum b (a - mean[c]) (batch-norm backward: a = x, b = dy),
//           where with ACT b is first multiplied by act'(y) (activation.glsl; y the saved
//           output of the activation that followed the batch norm): its backward fused in.
// Each result is scaled by `scale` and added to beta times what is there.
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "common.glsl"
#include "activation.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;
// VEC4: a, b and y read through RGBA32F texel views (when kernels::vec4_fits()); a4_off, b4_off
// and y4_off are their offsets there, in floats. A plane (n, c) of a spatial size that is not
// a multiple of 4 shares its first and last texels with its neighbours: their elements outside
// the plane are masked out.
layout(constant_id = 2) const bool VEC4 = false;
layout(constant_id = 3) const int ACT = 0;
layout(binding = 0) readonly buffer A { float a[]; };
layout(binding = 1) readonly buffer B { float b[]; };
layout(binding = 5) uniform samplerBuffer a4;
layout(binding = 6) uniform samplerBuffer b4;
layout(binding = 7) readonly buffer Y { float y[]; };
layout(binding = 8) uniform samplerBuffer y4;
layout(binding = 2) readonly buffer Mean { float mean[]; };
layout(binding = 3) buffer S0 { float s0[]; };
layout(binding = 4) buffer S1 { float s1[]; };
layout(push_constant) uniform Push {
  int batch, channels, spatial;
  float scale, beta;
  int a_off, b_off, mean_off, s0_off, s1_off, a4_off, b4_off, y_off, y4_off;
  float param;  // the activation's
} p;
const int L = int(gl_WorkGroupSize.x);
shared float partial[L][2];  // per subgroup (WORKGROUP_SUM)

void main() {
  const int c = int(gl_WorkGroupID.x), lane = int(gl_LocalInvocationID.x);
  const float m = MODE == 0 ? 0.0 : MODE == 1 ? a[p.a_off + c * p.spatial] : mean[p.mean_off + c];
  vec4 acc0 = vec4(0), acc1 = vec4(0);
  const int w = VEC4 ? 4 : 1;
  for (int n = 0; n < p.batch; ++n) {
    const int first = (n * p.channels + c) * p.spatial;  // the plane's first element
    const int end = (first + p.spatial + w - 1) / w;
    for (int t = first / w + lane; t < end; t += L) {
      vec4 av = VEC4 ? texelFetch(a4, p.a4_off / 4 + t) : vec4(a[p.a_off + t], m, m, m);
      vec4 bv = vec4(0);
      if (MODE == 2) {
        bv = VEC4 ? texelFetch(b4, p.b4_off / 4 + t) : vec4(b[p.b_off + t], 0, 0, 0);
        if (ACT != 0) {
          const vec4 yv = VEC4 ? texelFetch(y4, p.y4_off / 4 + t) : vec4(y[p.y_off + t]);
          [[unroll]] for (int j = 0; j < 4; ++j) bv[j] *= act_grad(ACT, yv[j], p.param);
        }
      }
      if (VEC4 && p.spatial % 4 != 0)  // by selection: what lies outside may be any bits
        [[unroll]] for (int j = 0; j < 4; ++j) {
          const bool outside = 4 * t + j < first || 4 * t + j >= first + p.spatial;
          av[j] = outside ? m : av[j];  // m: adds 0 in every mode (m = 0 in mode 0)
          bv[j] = outside ? 0.0 : bv[j];
        }
      if (MODE == 0) acc0 += av;  // m = 0: the scalar path's padding lanes add nothing
      else if (MODE == 1) {
        acc0 += av - m;
        acc1 += (av - m) * (av - m);
      }
      else {
        acc0 += bv;
        acc1 += bv * (av - m);
      }
    }
  }
  float sums[2] = float[2](dot(acc0, vec4(1)), dot(acc1, vec4(1)));
  WORKGROUP_SUM(sums, 2, partial);
  if (lane == 0) {
    const vec2 t = vec2(sums[0], sums[1]) * p.scale;
    if (MODE == 1) {  // t = (E[a - a0], E[(a - a0)^2])
      s0[p.s0_off + c] = m + t.x;
      s1[p.s1_off + c] = max(t.y - t.x * t.x, 0.0);
      return;
    }
    s0[p.s0_off + c] = t.x + (p.beta == 0.0 ? 0.0 : p.beta * s0[p.s0_off + c]);
    if (MODE == 2) s1[p.s1_off + c] = t.y + (p.beta == 0.0 ? 0.0 : p.beta * s1[p.s1_off + c]);
  }
}
