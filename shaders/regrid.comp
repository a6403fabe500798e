#version 450
#extension GL_GOOGLE_include_directive : require
// Lays an NCDHW tensor (any strides) out for the implicit GEMM of a convolution: zero-padded,
// split into stride phases, channel-major with the batch inside,
//   dst[c][phase][b][gz][gy][gx] = src[b][c][s * g + phase - pad]  (per axis; 0 outside),
// so that every tap of every output reads at one constant offset from the output's grid
// index: no im2col matrix. Channel c starts at c * cs; flat index f runs over len floats.
// SHIFT4 writes four copies, copy j holding the layout from element j on, so that the GEMM's
// vec4 texel reads start at any element (copy j: texel t = elements 4t + j .. 4t + j + 3).
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool SHIFT4 = false;
layout(binding = 0) readonly buffer Src { float src[]; };
layout(binding = 1) writeonly buffer Dst { float dst[]; };
layout(push_constant) uniform Push {
  int len, cs, channels, batch;
  int sz, sy, sx;  // stride = phases per axis
  int gz, gy, gx;  // grid
  int pz, py, px;  // front padding
  int dz, dy, dx;  // source extent
  int src_b, src_c, src_z, src_y, src_x;  // source strides
  int src_off, dst_off;
} p;

float value(int f) {
  if (f >= p.len) return 0.0;
  const int c = f / p.cs;
  int r = f - c * p.cs;
  const int g3 = p.gz * p.gy * p.gx, bg = p.batch * g3;
  if (c >= p.channels || r >= p.sz * p.sy * p.sx * bg) return 0.0;
  const int ph = r / bg;
  r -= ph * bg;
  const int b = r / g3;
  r -= b * g3;
  const int z = r / (p.gy * p.gx);
  r -= z * p.gy * p.gx;
  const int y = r / p.gx, x = r - y * p.gx;
  const int phz = ph / (p.sy * p.sx), phy = (ph / p.sx) % p.sy, phx = ph % p.sx;
  const int iz = p.sz * z + phz - p.pz, iy = p.sy * y + phy - p.py, ix = p.sx * x + phx - p.px;
  if (iz < 0 || iy < 0 || ix < 0 || iz >= p.dz || iy >= p.dy || ix >= p.dx) return 0.0;
  return src[p.src_off + b * p.src_b + c * p.src_c + iz * p.src_z + iy * p.src_y + ix * p.src_x];
}

void main() {
  const int f = int(flat_index());
  if (!SHIFT4) {
    if (f < p.len) dst[p.dst_off + f] = value(f);
    return;
  }
  if (f >= p.len + 3) return;
  const float v = value(f);
  [[unroll]] for (int j = 0; j < 4; ++j) {
    const int e = f - j;  // element e of copy j holds element e + j of the layout
    if (e >= 0 && e < p.len) dst[p.dst_off + j * p.len + e] = v;
  }
}
