#version 450
#extension GL_GOOGLE_include_directive : require
// Batch-norm application fused with the activation that follows it, one pass:
//   forward:  y = act(x scale[c] + shift[c])
//   backward: gx = scale[c] (g - TRAIN (s0[c] + (x - mean[c]) invstd[c]^2 s1[c]) / n), with g
//             the gradient at the batch norm's output (the activation's backward already
//             applied: s0, s1 are sums of it). N x C x S tensors; stats as in batchnorm_stats.comp.
#include "common.glsl"
#include "activation.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int ACT = 0;
layout(constant_id = 2) const bool BACKWARD = false;
layout(constant_id = 3) const bool TRAIN = true;
layout(binding = 0) readonly buffer X { float x[]; };
layout(binding = 1) readonly buffer Stats { float st[]; };
layout(binding = 2) readonly buffer G { float g_in[]; };  // backward
layout(binding = 3) writeonly buffer Out { float o[]; };
layout(push_constant) uniform Push {
  int total, channels, spatial;
  float param, n;
  int x_off, st_off, g_off, o_off;
} p;
void main() {
  const int i = int(flat_index());
  if (i >= p.total) return;
  const int C = p.channels, c = (i / p.spatial) % C, s = p.st_off + c;
  const float xv = x[p.x_off + i];
  if (!BACKWARD) {
    o[p.o_off + i] = act(ACT, fma(xv, st[s + 3 * C], st[s + 4 * C]), p.param);
    return;
  }
  float g = g_in[p.g_off + i];
  if (TRAIN) {
    const float invstd = st[s + 2 * C];
    g -= (st[s + 5 * C] + (xv - st[s]) * invstd * invstd * st[s + 6 * C]) / p.n;
  }
  o[p.o_off + i] = st[s + 3 * C] * g;
}
