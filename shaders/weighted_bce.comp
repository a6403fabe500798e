#version 450
#extension GL_GOOGLE_include_directive : require
// The 3D-NVS loss, fused: r[b][n] = sum_k p[b][k] V[b][k][n], clamped to [eps, 1 - eps],
// loss = mean over b, n of BCE(r, t) (each log clamped at -100 as PyTorch does). Without
// WEIGHTED, K = 1 and r = V: plain mean BCE.
//   MODE 0, workgroup (g, b) over a chunk of sample b's voxels, one pass over V and t: with
//          DV, dL/dV = p[b][k] dL/dr (dL/dr 0 where r was clamped; without WEIGHTED that is
//          dL/dr itself); into part[b][g] the chunk's loss and, with DP, its
//          dL/dp[k] = sum_n V[b][k][n] dL/dr[b][n], each summed over the lanes in a fixed order.
//   MODE 1, one invocation per output: loss = the sum of every chunk's, dp[b][k] = the sum of
//          sample b's chunks' (in chunk order: the same result on every run).
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "store64.glsl"
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;
layout(constant_id = 2) const bool WEIGHTED = true;
layout(constant_id = 3) const int K = 1;  // specialised: the per-view accumulators stay in registers
layout(constant_id = 4) const bool DV = false;
layout(constant_id = 5) const bool DP = false;
// VEC4: four voxels per lane, V and t read through RGBA32F texel views and dV written through a
// vec4 view (N a multiple of 4: kernels::vec4_fits()); N, chunk and their offsets are then in
// vec4s (V's and t's in their texel views). The scalar path loads one voxel into all four
// components and counts only the first.
layout(constant_id = 6) const bool VEC4 = false;
// R (VEC4): 1 or 2 consecutive vec4s a lane at each step; with 2 its dV stores go out in pairs
// (store64.glsl's STORE_VEC4_PAIR). N, the chunk and dV's offset are then even (the host checks).
// The pairs are a loop over h, not a loop over j in steps of 2: that one stayed a loop, and its
// indexing took dr[] out of registers (slower than R = 1).
layout(constant_id = 7) const int R = 1;
layout(binding = 0) readonly buffer V { float v[]; };
layout(binding = 1) readonly buffer P { float pr[]; };
layout(binding = 2) readonly buffer T { float t[]; };
layout(binding = 3) writeonly buffer DVOut { float dv[]; };
layout(binding = 3) writeonly buffer DVOut4 { vec4 dv4[]; };
WORDS_VIEW(3, DVOut8, dv8)
WIDE_WORDS_VIEW(3, DVOut16, dv16)
layout(binding = 4) buffer Part { float part[]; };  // B x chunks x (1 + K): loss, dp[0..K)
layout(binding = 5) writeonly buffer Loss { float loss[]; };
layout(binding = 6) writeonly buffer DPOut { float dp[]; };
layout(binding = 7) uniform samplerBuffer v4;
layout(binding = 8) uniform samplerBuffer t4;
layout(push_constant) uniform Push {
  int B, N, chunk, chunks;  // chunk: voxels per workgroup; chunks per sample
  float eps, inv_count;     // inv_count: 1 / (B N)
  int v_off, p_off, t_off, dv_off, part_off, loss_off, dp_off;
} p;
const int L = int(gl_WorkGroupSize.x);
const int W = 1 + K;  // partial sums per chunk
shared float partial[L][W];  // per subgroup (WORKGROUP_SUM)

vec4 load_v(int i) { return VEC4 ? texelFetch(v4, p.v_off + i) : vec4(v[p.v_off + i]); }
vec4 load_t(int i) { return VEC4 ? texelFetch(t4, p.t_off + i) : vec4(t[p.t_off + i]); }
void chunk_sums() {
  const int g = int(gl_WorkGroupID.x), b = int(gl_WorkGroupID.y), lane = int(gl_LocalInvocationID.x);
  // (Set by a branch: a select between vectors on a specialization constant became a constant
  // op that this device evaluated wrongly.)
  vec4 counted = vec4(1, 0, 0, 0);
  if (VEC4) counted = vec4(1);
  float pk[K];
  [[unroll]] for (int k = 0; k < K; ++k) pk[k] = WEIGHTED ? pr[p.p_off + b * K + k] : 1.0;
  float acc[W];
  [[unroll]] for (int j = 0; j < W; ++j) acc[j] = 0.0;
  const int end = min((g + 1) * p.chunk, p.N);
  for (int n = g * p.chunk + R * lane; n < end; n += R * L) {
    vec4 vk[K * R];
    vec4 r[R], dr[R];
    [[unroll]] for (int j = 0; j < R; ++j) r[j] = vec4(0);
    [[unroll]] for (int k = 0; k < K; ++k)[[unroll]] for (int j = 0; j < R; ++j) {
      vk[k * R + j] = load_v((b * K + k) * p.N + n + j);
      r[j] = fma(vec4(pk[k]), vk[k * R + j], r[j]);
    }
    [[unroll]] for (int j = 0; j < R; ++j) {
      const vec4 rc = clamp(r[j], p.eps, 1.0 - p.eps), tv = load_t(b * p.N + n + j);
      const vec4 term = -(tv * max(log(rc), -100.0) + (1.0 - tv) * max(log(1.0 - rc), -100.0));
      acc[0] += dot(term, counted);
      const bvec4 inside = bvec4(uvec4(greaterThanEqual(r[j], vec4(p.eps))) & uvec4(lessThanEqual(r[j], vec4(1.0 - p.eps))));
      dr[j] = mix(vec4(0), (rc - tv) / (rc * (1.0 - rc)) * p.inv_count, inside);
    }
    if (DV || DP) {
      [[unroll]] for (int k = 0; k < K; ++k) {
        const int i = p.dv_off + (b * K + k) * p.N + n;
        if (DV && !VEC4) dv[i] = pk[k] * dr[0].x;
        if (DV && VEC4 && R == 1) STORE_VEC4(dv8, dv4, i, pk[k] * dr[0]);
        if (DV && VEC4 && R > 1) [[unroll]] for (int h = 0; h < R / 2; ++h) STORE_VEC4_PAIR(dv16, dv4, i + 2 * h, pk[k] * dr[2 * h], pk[k] * dr[2 * h + 1]);
        if (DP) [[unroll]] for (int j = 0; j < R; ++j) acc[1 + k] += dot(vk[k * R + j] * dr[j], counted);
      }
    }
  }
  WORKGROUP_SUM(acc, W, partial);
  if (lane == 0)
    [[unroll]] for (int j = 0; j < W; ++j) part[p.part_off + (b * p.chunks + g) * W + j] = acc[j] * (j == 0 ? p.inv_count : 1.0);
}

void main() {
  if (MODE == 0) {
    chunk_sums();
    return;
  }
  const int i = int(gl_GlobalInvocationID.x);
  if (i == p.B * K) {
    float s = 0.0;
    for (int c = 0; c < p.B * p.chunks; ++c) s += part[p.part_off + c * W];
    loss[p.loss_off] = s;
  } else if (DP && i < p.B * K) {
    const int b = i / K, k = i - b * K;
    float s = 0.0;
    for (int c = 0; c < p.chunks; ++c) s += part[p.part_off + (b * p.chunks + c) * W + 1 + k];
    dp[p.dp_off + i] = s;
  }
}
