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
layout(binding = 0) buffer W { float w[]; };
layout(binding = 1) readonly buffer G { float g[]; };
layout(binding = 2) buffer M { float m[]; };
layout(binding = 3) buffer Vb { float v[]; };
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
  const float wv = w[p.w_off + i];
  const float gv = fma(g[p.g_off + i], clip, p.wd * wv);
  if (ADAM) {
    const float mv = mix(gv, m[p.m_off + i], p.b1), vv = mix(gv * gv, v[p.v_off + i], p.b2);
    m[p.m_off + i] = mv;
    v[p.v_off + i] = vv;
    w[p.w_off + i] = wv - p.lr / p.bc1 * mv / (sqrt(vv) / p.bc2_sqrt + p.eps);
  } else {
    const float mv = p.first != 0 ? gv : fma(p.b1, m[p.m_off + i], gv);
    m[p.m_off + i] = mv;
    w[p.w_off + i] = wv - p.lr * mv;
  }
}
