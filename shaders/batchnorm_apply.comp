#version 450
#extension GL_GOOGLE_include_directive : require
// Batch-norm application fused with the activation that follows it, one pass:
//   forward:  y = act(x scale[c] + shift[c])
//   backward: gx = scale[c] (g - TRAIN (s0[c] + (x - mean[c]) invstd[c]^2 s1[c]) / n), with g
//             the gradient at the batch norm's output: gy act'(y) for y the activation's saved
//             output (s0, s1 are sums of that g). N x C x S tensors; stats as in
//             batchnorm_stats.comp.
#include "common.glsl"
#include "activation.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int ACT = 0;
layout(constant_id = 2) const bool BACKWARD = false;
layout(constant_id = 3) const bool TRAIN = true;
// VEC4: four elements per invocation, x, g and y read through RGBA32F texel views and out
// written through a vec4 view (when kernels::vec4_fits()). A plane of a spatial size that is
// not a multiple of 4 shares its first and last texels with its neighbours: there only the
// plane's own elements are stored, one by one.
layout(constant_id = 4) const bool VEC4 = false;
layout(binding = 0) readonly buffer X { float x[]; };
layout(binding = 1) uniform samplerBuffer st;  // R32F texels: one fetch serves all lanes (storage loads go lane by lane)
layout(binding = 2) readonly buffer G { float g_in[]; };  // backward
layout(binding = 3) writeonly buffer Out { float o[]; };
layout(binding = 3) writeonly buffer Out4 { vec4 o4[]; };
layout(binding = 4) uniform samplerBuffer x4;
layout(binding = 5) uniform samplerBuffer g4;
layout(binding = 6) readonly buffer Y { float y[]; };  // backward with ACT: the activation's output
layout(binding = 7) uniform samplerBuffer y4;
layout(push_constant) uniform Push {
  int spatial, channels;
  float param, n;
  int x_off, st_off, g_off, o_off, y_off;  // x, g, o and y in vec4s when VEC4 (x, g and y then in their texel views)
} p;

// Workgroups (x, c, n) run over the texels (elements without VEC4) of plane (n, c): c is the
// same for the whole workgroup, so its coefficients are one texel fetch each, and no index is
// divided.
void main() {
  const int c = int(gl_WorkGroupID.y), plane = int(gl_WorkGroupID.z) * p.channels + c;
  const int w = VEC4 ? 4 : 1, first = plane * p.spatial;  // the plane's first element
  const int i = first / w + int(gl_GlobalInvocationID.x);
  if (i >= (first + p.spatial + w - 1) / w) return;
  const int C = p.channels, s = p.st_off + c;
  const vec4 xv = VEC4 ? texelFetch(x4, p.x_off + i) : vec4(x[p.x_off + i]);
  vec4 r;
  if (!BACKWARD) {
    const vec4 lin = fma(xv, vec4(texelFetch(st, s + 3 * C).x), vec4(texelFetch(st, s + 4 * C).x));
    [[unroll]] for (int j = 0; j < 4; ++j) r[j] = act(ACT, lin[j], p.param);
  } else {
    vec4 g = VEC4 ? texelFetch(g4, p.g_off + i) : vec4(g_in[p.g_off + i]);
    if (ACT != 0) {
      const vec4 yv = VEC4 ? texelFetch(y4, p.y_off + i) : vec4(y[p.y_off + i]);
      [[unroll]] for (int j = 0; j < 4; ++j) g[j] *= act_grad(ACT, yv[j], p.param);
    }
    if (TRAIN) {
      const float invstd = texelFetch(st, s + 2 * C).x;
      g -= (texelFetch(st, s + 5 * C).x + (xv - texelFetch(st, s).x) * invstd * invstd * texelFetch(st, s + 6 * C).x) / p.n;
    }
    r = texelFetch(st, s + 3 * C).x * g;
  }
  if (!VEC4) {
    o[p.o_off + i] = r.x;
  } else if (4 * i >= first && 4 * i + 4 <= first + p.spatial) {
    o4[p.o_off + i] = r;
  } else {
    [[unroll]] for (int j = 0; j < 4; ++j)
      if (4 * i + j >= first && 4 * i + j < first + p.spatial) o[4 * p.o_off + 4 * i + j] = r[j];
  }
}
