#version 450
#extension GL_GOOGLE_include_directive : require
// The 3D-NVS loss, fused: r[b][n] = sum_k p[b][k] V[b][k][n], clamped to [eps, 1 - eps],
// loss = mean over b, n of BCE(r, t) (each log clamped at -100 as PyTorch does).
//   MODE 0, per (b, n): the loss term / (B N) and dL/dr (0 where r was clamped). Without
//          WEIGHTED, K = 1 and r = V: plain mean BCE.
//   MODE 1, per (b, k, n): dL/dV = p[b][k] dL/dr[b][n].
//   MODE 2, one workgroup per (b, k): dL/dp = sum_n V[b][k][n] dL/dr[b][n], in a fixed order.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;
layout(constant_id = 2) const bool WEIGHTED = true;
layout(binding = 0) readonly buffer V { float v[]; };
layout(binding = 1) readonly buffer P { float pr[]; };
layout(binding = 2) readonly buffer T { float t[]; };
layout(binding = 3) buffer DR { float dr[]; };      // MODE 0 writes, 1 and 2 read
layout(binding = 4) writeonly buffer Out { float o[]; };  // MODE 0: loss terms; 1: dV; 2: dp
layout(push_constant) uniform Push {
  uvec2 div_N, div_K;  // fast_div() by N and by K: the index maps divide every element's index
  int B, K, N;
  float eps;
  int v_off, p_off, t_off, dr_off, o_off;
} p;
const int L = int(gl_WorkGroupSize.x);
shared float partial[L];

void main() {
  if (MODE == 0) {
    const int i = int(flat_index());
    if (i >= p.B * p.N) return;
    const int b = int(fast_div(uint(i), p.div_N)), n = i - b * p.N;
    float r = 0.0;
    if (WEIGHTED) {
      for (int k = 0; k < p.K; ++k) r = fma(pr[p.p_off + b * p.K + k], v[p.v_off + (b * p.K + k) * p.N + n], r);
    } else {
      r = v[p.v_off + i];
    }
    const float rc = clamp(r, p.eps, 1.0 - p.eps), tv = t[p.t_off + i];
    const float inv_count = 1.0 / float(p.B * p.N);
    const float lr = max(log(rc), -100.0), l1r = max(log(1.0 - rc), -100.0);
    o[p.o_off + i] = -(tv * lr + (1.0 - tv) * l1r) * inv_count;
    const bool inside = r >= p.eps && r <= 1.0 - p.eps;
    dr[p.dr_off + i] = inside ? (rc - tv) / (rc * (1.0 - rc)) * inv_count : 0.0;
  } else if (MODE == 1) {
    const int i = int(flat_index());
    if (i >= p.B * p.K * p.N) return;
    const int bk = int(fast_div(uint(i), p.div_N)), n = i - bk * p.N, b = int(fast_div(uint(bk), p.div_K));
    o[p.o_off + i] = pr[p.p_off + bk] * dr[p.dr_off + b * p.N + n];
  } else {
    const int bk = int(gl_WorkGroupID.x), lane = int(gl_LocalInvocationID.x), b = int(fast_div(uint(bk), p.div_K));
    float s = 0.0;
    for (int n = lane; n < p.N; n += L) s = fma(v[p.v_off + bk * p.N + n], dr[p.dr_off + b * p.N + n], s);
    partial[lane] = s;
    barrier();
    for (int w = L / 2; w > 0; w /= 2) {
      if (lane < w) partial[lane] += partial[lane + w];
      barrier();
    }
    if (lane == 0) o[p.o_off + bk] = partial[0];
  }
}
