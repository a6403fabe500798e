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
// above 1. QUADS (stride 1 or 2 along x; rows of whole texels unless INTERLEAVE): an
// invocation lays out four consecutive grid points of a row, decoding its indices once for
// the four and reading each sample's four source elements as two (at stride 2 three) RGBA32F
// texels instead of four R32F fetches (llvmpipe's fetch is a gather per lane either way; at
// stride 2 the transposed convolutions' data and weight passes ran 10-30% faster for it,
// bench/RESULTS.md); it stores vec4s: four points interleaved, or a texel of the layout (with
// SHIFT4 of each copy) instead of an element (storage stores go lane by lane on llvmpipe). (A texel of each copy per invocation from
// seven element-wise decodes measured no faster than one element each.)
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool SHIFT4 = false;
layout(constant_id = 2) const bool INTERLEAVE = false;
// TEXEL: src read through an R32F texel view (llvmpipe fetches texels for all lanes at once;
// storage loads go lane by lane), unless the view would exceed maxTexelBufferElements.
layout(constant_id = 3) const bool TEXEL = false;
layout(constant_id = 4) const bool QUADS = false;  // src_texels is then an RGBA32F view, dst_off a multiple of 4
// CHANNELS_LAST: one sample after the other, the channels of each grid point side by side (cs
// of them, a multiple of 4, zero from `channels` on), one texel per invocation:
//   dst4[(((b * gz + z) * gy + y) * gx + x) * cs / 4 + q] = channels 4q .. 4q + 3 at (z, y, x),
// for a forward whose K steps run over the channels at each tap (conv.cpp's
// plan_point_columns()); no phases (strides are in that pass's column starts). f counts texels:
// q by div_cs (cs / 4), then x, y, z and b by div_gx, div_gy, div_gz.
layout(constant_id = 5) const bool CHANNELS_LAST = false;
layout(binding = 0) readonly buffer Src { float src[]; };
layout(binding = 1) writeonly buffer Dst { float dst[]; };
layout(binding = 1) writeonly buffer Dst4 { vec4 dst4[]; };  // INTERLEAVE, QUADS and CHANNELS_LAST
layout(binding = 2) uniform samplerBuffer src_texels;
layout(push_constant) uniform Push {
  int len, cs, channels, batch;
  int sz, sy, sx;  // stride = phases per axis
  int gz, gy, gx;  // grid
  int pz, py, px;  // front padding
  int dz, dy, dx;  // source extent
  int src_off, dst_off;
  int samples, src_texel_off;  // src_texel_off: src's offset in its texel view, in elements
  int row_points, quads;  // QUADS: grid points a row (gx, cs then count quads) and invocations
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

// QUADS: the source elements of grid points 4 xq .. 4 xq + 3 of a row of sample b, zero in
// the padding and from sample `samples` on: the RGBA32F texels around them, shifted (two at
// stride 1 along x, three at stride 2: every other element).
vec4 source_quad(uint c, uint ph, int b, uint z, uint y, uint xq) {
  // A row in the padding along z or y, or past the channels or phases, is zero.
  const int phases = p.sz * p.sy * p.sx;
  int phz = 0, phy = 0, phx = 0;
  if (phases > 1) phz = int(ph) / (p.sy * p.sx), phy = int(ph) / p.sx % p.sy, phx = int(ph) % p.sx;
  const int iz = p.sz * int(z) + phz - p.pz, iy = p.sy * int(y) + phy - p.py, ix0 = p.sx * 4 * int(xq) + phx - p.px;
  const bool row = int(c) < p.channels && int(ph) < phases && iz >= 0 && iy >= 0 && iz < p.dz && iy < p.dy && b < p.samples;
  const int e = p.src_texel_off + ((int(c) * p.dz + iz) * p.dy + iy) * p.dx + ix0 + min(b, p.samples - 1) * p.channels * p.dz * p.dy * p.dx;
  // e >> 2 floors and e & 3 is e mod 4 for e < 0 too; clamped fetches only feed elements
  // the mask drops.
  const int last = textureSize(src_texels) - 1;
  const vec4 t0 = texelFetch(src_texels, clamp(e >> 2, 0, last)), t1 = texelFetch(src_texels, clamp((e >> 2) + 1, 0, last));
  const int sh = e & 3;
  vec4 q;
  if (p.sx == 1) {
    q = sh == 0 ? t0 : sh == 1 ? vec4(t0.yzw, t1.x) : sh == 2 ? vec4(t0.zw, t1.xy) : vec4(t0.w, t1.xyz);
  } else {
    const vec4 t2 = texelFetch(src_texels, clamp((e >> 2) + 2, 0, last));
    q = sh == 0 ? vec4(t0.xz, t1.xz) : sh == 1 ? vec4(t0.yw, t1.yw) : sh == 2 ? vec4(t0.z, t1.xz, t2.x) : vec4(t0.w, t1.yw, t2.y);
  }
  [[unroll]] for (int k = 0; k < 4; ++k) q[k] = row && ix0 + p.sx * k >= 0 && ix0 + p.sx * k < p.dx ? q[k] : 0.0;
  return q;
}

// QUADS with INTERLEAVE: grid points 4 xq .. 4 xq + 3 of a row, four samples each (texels of
// the layout); f counts quads, qx = gx a row.
void interleave_quad(uint f) {
  uint c, ph, group, z, y, xq;
  decode(f, c, ph, group, z, y, xq);
  vec4 s[4];  // s[j][k]: sample 4 group + j at point 4 xq + k
  [[unroll]] for (int j = 0; j < 4; ++j) s[j] = source_quad(c, ph, 4 * int(group) + j, z, y, xq);
  // Rows of quads are rows of the layout (a channel holds whole rows), the last channel's
  // followed by the layout's tail, up to len.
  const int first = int(fast_div(f, p.div_gx)) * p.row_points + 4 * int(xq);
  [[unroll]] for (int k = 0; k < 4; ++k)
    if (4 * int(xq) + k < p.row_points && first + k < p.len / 4) dst4[p.dst_off / 4 + first + k] = vec4(s[0][k], s[1][k], s[2][k], s[3][k]);
}

// QUADS without INTERLEAVE (rows of whole texels: gx a multiple of 4): texel t of the layout,
// the quad of one row, and with SHIFT4 texel t of every copy, from texels t and t + 1 (a, n).
vec4 layout_texel(uint t) {
  if (4 * t >= uint(p.len)) return vec4(0);
  uint c, ph, b, z, y, xq;
  decode(t, c, ph, b, z, y, xq);
  return source_quad(c, ph, int(b), z, y, xq);
}
void store_texel(uint t, vec4 a, vec4 n) {
  const int d = p.dst_off / 4 + int(t);
  dst4[d] = a;
  if (!SHIFT4) return;
  const int copy = p.len / 4;  // texels between copies
  dst4[d + copy] = vec4(a.yzw, n.x);
  dst4[d + 2 * copy] = vec4(a.zw, n.xy);
  dst4[d + 3 * copy] = vec4(a.w, n.xyz);
}
// With SHIFT4 an invocation stores texels 2u and 2u + 1 of every copy from texels 2u .. 2u + 2
// of the layout: three decodes and source reads for two texels, where an invocation per texel
// computed every texel twice (for its own copies and for its neighbour's).
void texel_quads(uint u) {
  if (!SHIFT4) {
    store_texel(u, layout_texel(u), vec4(0));
    return;
  }
  const uint t = 2 * u;
  const vec4 a = layout_texel(t), b = layout_texel(t + 1);
  store_texel(t, a, b);
  if (int(t) + 1 < p.quads) store_texel(t + 1, b, layout_texel(t + 2));
}

void channels_last_texel(uint f) {
  const uint point = fast_div(f, p.div_cs), q = f - point * uint(p.cs / 4);
  const uint row = fast_div(point, p.div_gx), x = point - row * uint(p.gx);
  const uint zy = fast_div(row, p.div_gy), y = row - zy * uint(p.gy);
  const uint b = fast_div(zy, p.div_gz), z = zy - b * uint(p.gz);
  vec4 v;
  [[unroll]] for (uint j = 0; j < 4; ++j) {  // a load at a clamped index, then a selection
    const int i = source_index(4 * q + j, 0, z, y, x);
    const float t = load(b, max(i, 0));
    v[j] = i < 0 ? 0.0 : t;
  }
  dst4[p.dst_off / 4 + f] = v;
}

void main() {
  const int f = int(flat_index());
  if (CHANNELS_LAST) {
    if (f < p.quads) channels_last_texel(uint(f));
    return;
  }
  if (QUADS) {
    if (INTERLEAVE) {
      if (f < p.quads) interleave_quad(uint(f));
    } else if (f < (SHIFT4 ? (p.quads + 1) / 2 : p.quads)) {
      texel_quads(uint(f));
    }
    return;
  }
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

