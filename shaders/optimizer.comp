#version 450
#extension GL_GOOGLE_include_directive : require
// One fused pass per parameter buffer (PyTorch's torch.optim semantics):
//   ADAM: g = clip g + wd w; m = b1 m + (1 - b1) g; v = b2 v + (1 - b2) g^2;
//         w -= lr / (1 - b1^t) m / (sqrt(v) / sqrt(1 - b2^t) + eps)   (L2 decay, not AdamW)
//   SGD:  g = clip g + wd w; m = mu m + g (m = g on the first step); w -= lr m
// clip = min(1, max_norm / (norm + 1e-6)) from the global gradient norm's square in sumsq[0]
// (gradient clipping as torch.nn.utils.clip_grad_norm_); 1 when max_norm <= 0.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool ADAM = true;
// VEC4: n and the offsets are in vec4s (when kernels::vec4_fits()).
layout(constant_id = 2) const bool VEC4 = false;
layout(binding = 0) buffer W { float w[]; };
layout(binding = 1) readonly buffer G { float g[]; };
layout(binding = 2) buffer M { float m[]; };
layout(binding = 3) buffer Vb { float v[]; };
layout(binding = 0) buffer W4 { vec4 w4[]; };
layout(binding = 1) readonly buffer G4 { vec4 g4[]; };
layout(binding = 2) buffer M4 { vec4 m4[]; };
layout(binding = 3) buffer Vb4 { vec4 v4[]; };
layout(binding = 4) readonly buffer SumSq { float sumsq[]; };
layout(push_constant) uniform Push {
  int n;
  float lr, b1, b2, eps, wd, bc1, bc2_sqrt, max_norm;
  int first;
  int w_off, g_off, m_off, v_off, sumsq_off;
} p;
void main() {
  const int i = int(flat_index());
  if (i >= p.n) return;
  const float clip = p.max_norm > 0.0 ? min(1.0, p.max_norm / (sqrt(sumsq[p.sumsq_off]) + 1e-6)) : 1.0;
  // Scalars ride in the first lane of a vec4 when !VEC4.
  const int wi = p.w_off + i, gi = p.g_off + i, mi = p.m_off + i, vi = p.v_off + i;
  const vec4 wv = VEC4 ? w4[wi] : vec4(w[wi]);
  const vec4 gv = fma(VEC4 ? g4[gi] : vec4(g[gi]), vec4(clip), p.wd * wv);
  const vec4 mo = VEC4 ? m4[mi] : vec4(m[mi]);
  vec4 mv, wn;
  if (ADAM) {
    mv = mix(gv, mo, p.b1);
    const vec4 vv = mix(gv * gv, VEC4 ? v4[vi] : vec4(v[vi]), p.b2);
    wn = wv - p.lr / p.bc1 * mv / (sqrt(vv) / p.bc2_sqrt + p.eps);
    if (VEC4) v4[vi] = vv;
    else v[vi] = vv.x;
  } else {
    mv = p.first != 0 ? gv : fma(vec4(p.b1), mo, gv);
    wn = wv - p.lr * mv;
  }
  if (VEC4) {
    m4[mi] = mv;
    w4[wi] = wn;
  } else {
    m[mi] = mv.x;
    w[wi] = wn.x;
  }
}
