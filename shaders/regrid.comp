#version 450
#extension GL_GOOGLE_include_directive : require
// Lays a contiguous NCDHW tensor out for the implicit GEMM of a convolution: zero-padded,
// split into stride phases, channel-major with the batch inside,
//   dst[c][phase][b][gz][gy][gx] = src[b][c][s * g + phase - pad]  (per axis; 0 outside),
// so that every tap of every output reads at one constant offset from the output's grid
// index: no im2col matrix. Channel c starts at c * cs; flat index f runs over len floats.
// SHIFT4 writes four copies, copy j holding the layout from element j on, so that the GEMM's
// vec4 texel reads start at any element (copy j: texel t = elements 4t + j .. 4t + j + 3).
// INTERLEAVE instead puts samples 4j .. 4j + 3 side by side at each grid point,
//   dst[c][phase][j][gz][gy][gx][4],
// so that a tap's offset is a whole number of texels and one copy serves every tap; `batch`
// is then the number of groups of four, and samples from `samples` on are zero.
// The index arithmetic is fast_div() by constants (CPU devices divide lane by lane; the
// divisions were this kernel's cost); the stride-phase split divides only when a stride is
// above 1. (One texel of each copy per invocation, as vec4 stores, measured no faster.)
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool SHIFT4 = false;
layout(constant_id = 2) const bool INTERLEAVE = false;
// TEXEL: src read through an R32F texel view (llvmpipe fetches texels for all lanes at once;
// storage loads go lane by lane), unless the view would exceed maxTexelBufferElements.
layout(constant_id = 3) const bool TEXEL = false;
layout(binding = 0) readonly buffer Src { float src[]; };
layout(binding = 1) writeonly buffer Dst { float dst[]; };
layout(binding = 1) writeonly buffer Dst4 { vec4 dst4[]; };  // INTERLEAVE: dst_off a multiple of 4
layout(binding = 2) uniform samplerBuffer src_texels;
layout(push_constant) uniform Push {
  int len, cs, channels, batch;
  int sz, sy, sx;  // stride = phases per axis
  int gz, gy, gx;  // grid
  int pz, py, px;  // front padding
  int dz, dy, dx;  // source extent
  int src_off, dst_off;
  int samples, src_texel_off;  // src_texel_off: src's offset in its texel view
  uvec2 div_cs, div_gx, div_gy, div_gz, div_batch;  // fast_div() by cs, gx, gy, gz, batch
} p;

// Where grid point (z, y, x) of phase ph in channel c lies in sample 0 of the source; -1 in
// the padding (and past the channels or phases).
int source_index(uint c, uint ph, uint z, uint y, uint x) {
  const int phases = p.sz * p.sy * p.sx;
  if (int(c) >= p.channels || int(ph) >= phases) return -1;
  int phz = 0, phy = 0, phx = 0;
  if (phases > 1) phz = int(ph) / (p.sy * p.sx), phy = (int(ph) / p.sx) % p.sy, phx = int(ph) % p.sx;
  const int iz = p.sz * int(z) + phz - p.pz, iy = p.sy * int(y) + phy - p.py, ix = p.sx * int(x) + phx - p.px;
  if (iz < 0 || iy < 0 || ix < 0 || iz >= p.dz || iy >= p.dy || ix >= p.dx) return -1;
  return (int(c) * p.dz + iz) * p.dy * p.dx + iy * p.dx + ix;
}

// Sample b's element at source index i of sample 0 (i >= 0).
float load(uint b, int i) {
  i += int(b) * p.channels * p.dz * p.dy * p.dx;
  return TEXEL ? texelFetch(src_texels, p.src_texel_off + i).x : src[p.src_off + i];
}

// Point f of the layout: with INTERLEAVE, f counts grid points (texels) and `group` is the
// group of four samples there; otherwise f counts elements and `group` is the sample.
void decode(uint f, out uint c, out uint ph, out uint group, out uint z, out uint y, out uint x) {
  c = fast_div(f, p.div_cs);
  const uint r = f - c * uint(p.cs);
  const uint row = fast_div(r, p.div_gx);
  x = r - row * uint(p.gx);
  const uint zy = fast_div(row, p.div_gy);
  y = row - zy * uint(p.gy);
  const uint pb = fast_div(zy, p.div_gz);
  z = zy - pb * uint(p.gz);
  ph = fast_div(pb, p.div_batch);
  group = pb - ph * uint(p.batch);
}

float value(int f) {
  if (f >= p.len) return 0.0;
  uint c, ph, b, z, y, x;
  decode(uint(f), c, ph, b, z, y, x);
  const int i = source_index(c, ph, z, y, x);
  return i < 0 || int(b) >= p.samples ? 0.0 : load(b, i);
}

void main() {
  const int f = int(flat_index());
  if (INTERLEAVE) {  // one grid point per invocation, its four samples (cs is then in points)
    if (4 * f >= p.len) return;
    uint c, ph, group, z, y, x;
    decode(uint(f), c, ph, group, z, y, x);
    // Loads at clamped indices, then selections: branching per lane on the padding and on
    // the batch's end cost more than the loads.
    const int i = source_index(c, ph, z, y, x);
    vec4 v;
    [[unroll]] for (uint j = 0; j < 4; ++j) {
      const uint b = 4 * group + j;
      const float t = load(min(b, uint(p.samples) - 1), max(i, 0));
      v[j] = i >= 0 && b < uint(p.samples) ? t : 0.0;
    }
    dst4[p.dst_off / 4 + f] = v;
    return;
  }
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

