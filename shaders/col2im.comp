#version 450
#extension GL_GOOGLE_include_directive : require
// The second half of a convolution's backward-data (a transposed convolution's forward) done
// as a scatter (kernels/conv.cpp, plan_scatter()): the GEMM left every tap's contribution in
//   cols[(c * taps + t) * n_cols + column(b, o)],   t = (kz * ky_n + ky) * kx_n + kx,
// for every grid point o of the gradient; element i of the result sums the taps that land on
// it, i + pad = stride * o + k with 0 <= o < grid per axis (dilation 1), plus bias[c]:
//   dst[b][c][i] = bias[c] + sum cols[(c, t)][column(b, o)].
// column(b, o) is b * g3 + o, or with INTERLEAVE (samples side by side in fours)
// 4 (b / 4 * g3 + o) + b % 4: then an invocation sums four samples at once, as vec4 texels
// (one sample per invocation read through storage or R32F texels cost the 2^3 forward about
// 5 ms of its 19-20; four per vec4 texel, about 1). Per axis the taps are k = r, r + s, ... with
// r = (i + pad) % s, reaching o = (i + pad) / s - j. Kernel and stride are specialization
// constants, so those divisions are shifts and the loops unroll into ceil(k / s) taps an axis,
// each fetched at a clamped index and selected: llvmpipe divides by a push constant lane by lane
// and runs loops of per-lane bounds under masks (the paper's transposed convolution 128 -> 64
// from 4^3 spent 0.78-0.80 ms of its 2.3 here, unrolled 0.30: bench/RESULTS.md).
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool INTERLEAVE = false;
layout(constant_id = 2) const bool HAS_BIAS = false;
layout(constant_id = 3) const int KZ = 1;
layout(constant_id = 4) const int KY = 1;
layout(constant_id = 5) const int KX = 1;
layout(constant_id = 6) const int SZ = 1;
layout(constant_id = 7) const int SY = 1;
layout(constant_id = 8) const int SX = 1;
const int TZ = (KZ + SZ - 1) / SZ, TY = (KY + SY - 1) / SY, TX = (KX + SX - 1) / SX;  // taps an axis, at most
layout(binding = 0) uniform samplerBuffer cols;  // R32F, or RGBA32F with INTERLEAVE
layout(binding = 1) writeonly buffer Dst { float dst[]; };
layout(binding = 2) readonly buffer Bias { float bias[]; };
layout(push_constant) uniform Push {
  uvec2 div_x, div_y, div_z, div_c;  // fast_div() by ix, iy, iz, channels
  int total, channels, n_cols, g3;  // total: results, or with INTERLEAVE results of one sample in four
  int iz, iy, ix;                   // result extent
  int gz, gy, gx;                   // grid of the gradient
  int pz, py, px;
  int cols_off, dst_off, bias_off, batch;
} p;

void main() {
  const uint f = flat_index();
  if (int(f) >= p.total) return;
  const uint r1 = fast_div(f, p.div_x), r2 = fast_div(r1, p.div_y), r3 = fast_div(r2, p.div_z), b = fast_div(r3, p.div_c);
  const int x = int(f - r1 * uint(p.ix)), y = int(r1 - r2 * uint(p.iy)), z = int(r2 - r3 * uint(p.iz));
  const int c = int(r3 - b * uint(p.channels));  // b: the sample, or with INTERLEAVE the group of four
  const int az = z + p.pz, ay = y + p.py, ax = x + p.px;
  const int rz = az % SZ, ry = ay % SY, rx = ax % SX;
  const int qz = az / SZ, qy = ay / SY, qx = ax / SX;
  // In texels: INTERLEAVE's rows and points are whole texels.
  const int unit = INTERLEAVE ? 4 : 1;
  const int row = p.n_cols / unit, base = p.cols_off / unit + c * KZ * KY * KX * row + int(b) * p.g3;
  vec4 acc = vec4(HAS_BIAS ? bias[p.bias_off + c] : 0.0);
  [[unroll]] for (int jz = 0; jz < TZ; ++jz) {
    const int kz = rz + jz * SZ, oz = qz - jz;
    const bool in_z = kz < KZ && oz >= 0 && oz < p.gz;
    [[unroll]] for (int jy = 0; jy < TY; ++jy) {
      const int ky = ry + jy * SY, oy = qy - jy;
      const bool in_y = in_z && ky < KY && oy >= 0 && oy < p.gy;
      [[unroll]] for (int jx = 0; jx < TX; ++jx) {
        const int kx = rx + jx * SX, ox = qx - jx;
        const bool inside = in_y && kx < KX && ox >= 0 && ox < p.gx;
        const int t = (kz * KY + ky) * KX + kx, o = (oz * p.gy + oy) * p.gx + ox;
        const vec4 v = texelFetch(cols, inside ? base + t * row + o : base);
        acc += inside ? v : vec4(0.0);
      }
    }
  }
  const int per_sample = p.channels * p.iz * p.iy * p.ix, at = p.dst_off + c * p.iz * p.iy * p.ix + (z * p.iy + y) * p.ix + x;
  if (!INTERLEAVE) {
    dst[at + int(b) * per_sample] = acc.x;
    return;
  }
  [[unroll]] for (int j = 0; j < 4; ++j)
    if (4 * int(b) + j < p.batch) dst[at + (4 * int(b) + j) * per_sample] = acc[j];
}
