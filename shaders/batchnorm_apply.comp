#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
// Batch-norm application fused with the activation that follows it, one pass over N x C x S
// tensors (batchnorm.glsl's bn_forward and bn_backward), in either of kernels/batchnorm.cpp's
// plans:
//   split (PER_CHANNEL false): workgroups (x, c, n) over the texels (elements without VEC4) of
//     plane (n, c), the coefficients already in st (channel_reduce.comp, batchnorm_stats.comp);
//   per channel (training only): a workgroup per channel first sums its statistics
//     (channel_sums.glsl: the forward's moments, the backward's s0 and s1), makes its
//     coefficients (the forward's, or dgamma and dbeta) and then applies them, its second
//     read of the channel from cache.
#include "common.glsl"
#include "activation.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int ACT = 0;
layout(constant_id = 2) const bool BACKWARD = false;
layout(constant_id = 3) const bool TRAIN = true;
// VEC4: x, g and y read through RGBA32F texel views and out written through a vec4 view (when
// kernels::vec4_fits()). A plane of a spatial size that is not a multiple of 4 shares its first
// and last texels with its neighbours: there only the plane's own elements are stored, one by one.
layout(constant_id = 4) const bool VEC4 = false;
layout(constant_id = 5) const bool PER_CHANNEL = false;
// A spatial size that is a multiple of 4: no texel is shared, and every store is a vec4's (the
// masks cost more than the arithmetic on llvmpipe, which runs the masked stores lane by lane).
layout(constant_id = 6) const bool WHOLE_TEXELS = false;
#include "channel_sums.glsl"  // bindings 0-5: x as a, g (the backward's gradient) as b, y
layout(binding = 6) uniform samplerBuffer st4;  // st as R32F texels: one fetch serves all lanes (storage loads go lane by lane)
layout(binding = 7) writeonly buffer Out { float o[]; };
layout(binding = 7) writeonly buffer Out4 { vec4 o4[]; };
#define BN_BINDING 8
#include "batchnorm.glsl"
layout(push_constant) uniform Push {
  ChannelSpan span;
  BnBindings bn;
  float n, inv_n, eps, momentum, accumulate;  // inv_n = 1 / n as channel_moments() rounds it
  int st4_off, o_off;
} p;
const int L = int(gl_WorkGroupSize.x);
shared float partial[L][2];  // per subgroup (WORKGROUP_SUM)
shared float k[2];           // the per-channel plan's (scale, shift) or (s0, s1), from invocation 0

// Texel (element) i of plane `plane`: f = (scale, shift) forward; backward kb = (scale, mean,
// invstd) and sums = (s0, s1, n).
void apply_texel(int plane, int i, vec2 f, vec3 kb, vec3 sums) {
  const int first = plane * p.span.spatial;  // the plane's first element
  const vec4 xv = VEC4 ? texelFetch(a4, p.span.a4_off / 4 + i) : vec4(a[p.span.a_off + i]);
  vec4 r;
  if (!BACKWARD) {
    r = bn_forward(xv, f.x, f.y, ACT, p.span.param);
  } else {
    const vec4 g = VEC4 ? texelFetch(b4, p.span.b4_off / 4 + i) : vec4(b[p.span.b_off + i]);
    const vec4 yv = ACT == 0 ? vec4(0) : VEC4 ? texelFetch(y4, p.span.y4_off / 4 + i) : vec4(y[p.span.y_off + i]);
    r = bn_backward(xv, g, yv, kb, sums, TRAIN, ACT, p.span.param);
  }
  if (!VEC4) {
    o[p.o_off + i] = r.x;
  } else if (WHOLE_TEXELS || (4 * i >= first && 4 * i + 4 <= first + p.span.spatial)) {
    o4[p.o_off / 4 + i] = r;
  } else {
    [[unroll]] for (int j = 0; j < 4; ++j)
      if (4 * i + j >= first && 4 * i + j < first + p.span.spatial) o[p.o_off + 4 * i + j] = r[j];
  }
}

float coefficient(int c, int row) {
  return texelFetch(st4, p.st4_off + row * p.bn.channels + c).x;
}

void main() {
  const int C = p.span.channels, w = VEC4 ? 4 : 1;
  if (!PER_CHANNEL) {  // c is the same for the whole workgroup: its coefficients are one fetch each
    const int c = int(gl_WorkGroupID.y), plane = int(gl_WorkGroupID.z) * C + c;
    const int first = plane * p.span.spatial, i = first / w + int(gl_GlobalInvocationID.x);
    if (i >= (first + p.span.spatial + w - 1) / w) return;
    const vec2 f = vec2(coefficient(c, 3), coefficient(c, 4));
    const vec3 kb = vec3(f.x, TRAIN ? coefficient(c, 0) : 0.0, TRAIN ? coefficient(c, 2) : 0.0);
    const vec3 sums = TRAIN ? vec3(coefficient(c, 5), coefficient(c, 6), p.n) : vec3(0, 0, 1);
    apply_texel(plane, i, f, kb, sums);
    return;
  }
  const int c = int(gl_WorkGroupID.x), lane = int(gl_LocalInvocationID.x);
  // The forward's moments are shifted by the channel's first element, the backward's by its mean.
  const float m = BACKWARD ? coefficient(c, 0) : a[p.span.a_off + c * p.span.spatial];
  const vec2 share = channel_sums(BACKWARD ? 2 : 1, p.span, c, lane, L, m);
  float sums[2] = float[2](share.x, share.y);
  WORKGROUP_SUM(sums, 2, partial);
  if (lane == 0) {
    if (!BACKWARD) {
      const vec2 moments = channel_moments(vec2(sums[0], sums[1]) * p.inv_n, m);
      const vec2 f = bn_training_coefficients(p.bn, c, moments.x, moments.y, p.n, p.eps, p.momentum);
      k[0] = f.x;
      k[1] = f.y;
    } else {
      bn_parameter_gradients(p.bn, c, sums[0], sums[1], p.accumulate);
      k[0] = sums[0];
      k[1] = sums[1];
    }
  }
  barrier();
  const vec2 f = vec2(k[0], k[1]);
  const vec3 kb = vec3(coefficient(c, 3), m, coefficient(c, 2)), s01 = vec3(k[0], k[1], p.n);
  for (int n = 0; n < p.span.batch; ++n) {
    const int plane = n * C + c, first = plane * p.span.spatial, end = (first + p.span.spatial + w - 1) / w;
    for (int i = first / w + lane; i < end; i += L) apply_texel(plane, i, f, kb, s01);
  }
}
