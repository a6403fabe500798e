#version 450
#extension GL_GOOGLE_include_directive : require
// Max pooling over N x C x D x H x W (D = 1 for 2-D), PyTorch's semantics: padding counts as
// -inf, the first maximum in window order wins, and its flat input index is kept (as int
// bits in a float tensor) for the backward. Where windows overlap the backward gathers rather
// than scatters: each input sums the gradients of the windows whose argmax it is, in a fixed
// order, so it needs no atomics and the result is deterministic.
#include "common.glsl"
// The window is specialised (few shapes per model), so the stride divisions compile to
// multiplies; the index decomposition uses fast_div().
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool BACKWARD = false;
layout(constant_id = 2) const int KD = 1;
layout(constant_id = 3) const int KH = 1;
layout(constant_id = 4) const int KW = 1;
layout(constant_id = 5) const int SD = 1;
layout(constant_id = 6) const int SH = 1;
layout(constant_id = 7) const int SW = 1;
layout(constant_id = 8) const int PD = 0;
layout(constant_id = 9) const int PH = 0;
layout(constant_id = 10) const int PW = 0;
// Backward where windows do not overlap (stride >= kernel): dst was zeroed, and each output
// puts its gradient at its argmax; otherwise each input gathers from its windows.
layout(constant_id = 11) const bool SCATTER = false;
// X4: each invocation takes four consecutive dst elements (dst's size a multiple of 4, dst and
// argmax offsets too): one index decomposition and vec4 stores for four; scattering, four
// neighbouring outputs of a plane (its size a multiple of 4), their argmax read as one ivec4.
layout(constant_id = 12) const bool X4 = false;
// TEXEL: src read through an R32F texel view (llvmpipe fetches texels for all lanes at once;
// storage loads go lane by lane), unless the view would exceed maxTexelBufferElements.
layout(constant_id = 13) const bool TEXEL = false;
layout(binding = 0) readonly buffer In { float src[]; };  // forward: x; backward: gy
layout(binding = 3) uniform samplerBuffer src_texels;
layout(binding = 1) buffer Arg { int argmax[]; };        // per output: index into the input plane
layout(binding = 2) writeonly buffer Out { float dst[]; };  // forward: y; backward: gx
layout(binding = 1) buffer Arg4 { ivec4 argmax4[]; };
layout(binding = 2) writeonly buffer Out4 { vec4 dst4[]; };
layout(push_constant) uniform Push {
  uvec2 div_plane, div_slice, div_row;  // by the dst plane, slice (h w) and row (w) sizes, in groups of 4 along x with X4
  int total;  // invocations: dst elements, or groups of 4 with X4
  int id, ih, iw, od, oh, ow;
  int src_off, arg_off, dst_off;  // with X4 dst_off in vec4s, and arg_off where argmax4 is used
  int src_texel_off;               // src's offset in its texel view
} p;

float src_at(int i) { return TEXEL ? texelFetch(src_texels, p.src_texel_off + i).x : src[p.src_off + i]; }
const int W = X4 ? 4 : 1;

// The window maximum of the output at (z, y, x) of the src plane starting at `base`: its value and
// its index in the input plane (the first maximum in window order; a NaN wins, the last one
// as in PyTorch's kernels).
void window_max(int base, int z, int y, int x, out float best, out int best_at) {
  best = -1.0 / 0.0;
  best_at = -1;
  for (int kz = 0; kz < KD; ++kz) {
    const int iz = z * SD - PD + kz;
    if (PD > 0 && (iz < 0 || iz >= p.id)) continue;  // unpadded windows lie inside (the output size is floored)
    for (int ky = 0; ky < KH; ++ky) {
      const int iy = y * SH - PH + ky;
      if (PH > 0 && (iy < 0 || iy >= p.ih)) continue;
      for (int kx = 0; kx < KW; ++kx) {
        const int ix = x * SW - PW + kx;
        if (PW > 0 && (ix < 0 || ix >= p.iw)) continue;
        const int a = (iz * p.ih + iy) * p.iw + ix;
        const float v = src_at(base + a);
        if (v > best || best_at < 0 || isnan(v)) {
          best = v;
          best_at = a;
        }
      }
    }
  }
}

// The gradient of the input at (z, y, x) of a plane whose outputs start at `obase`: the sum
// over the windows o with o * s - pad <= z < o * s - pad + k (numerators kept non-negative)
// whose argmax it is.
float window_grad(int obase, int z, int y, int x) {
  const int at = (z * p.ih + y) * p.iw + x;
  const int z0 = max(0, (z + PD - KD + SD) / SD), z1 = min(p.od - 1, (z + PD) / SD);
  const int y0 = max(0, (y + PH - KH + SH) / SH), y1 = min(p.oh - 1, (y + PH) / SH);
  const int x0 = max(0, (x + PW - KW + SW) / SW), x1 = min(p.ow - 1, (x + PW) / SW);
  float g = 0.0;
  for (int oz = z0; oz <= z1; ++oz)
    for (int oy = y0; oy <= y1; ++oy)
      for (int ox = x0; ox <= x1; ++ox) {
        const int o = obase + (oz * p.oh + oy) * p.ow + ox;
        if (argmax[p.arg_off + o] == at) g += src_at(o);
      }
  return g;
}

void main() {
  const int i = int(flat_index());
  if (i >= p.total) return;
  if (BACKWARD && SCATTER) {  // i runs over the outputs (groups of W)
    const int base = p.dst_off + int(fast_div(uint(i), p.div_plane)) * p.id * p.ih * p.iw;
    const ivec4 at = X4 ? argmax4[p.arg_off + i] : ivec4(argmax[p.arg_off + i]);
    [[unroll]] for (int j = 0; j < W; ++j) dst[base + at[j]] = src_at(i * W + j);
    return;
  }
  // dst coordinates of element i W: plane, z, y, x; the other W - 1 follow it in memory order,
  // across rows and planes (dst rows need not be whole vec4s).
  const int depth = BACKWARD ? p.id : p.od, height = BACKWARD ? p.ih : p.oh, row = BACKWARD ? p.iw : p.ow;
  const int slice = height * row, e = i * W;
  int plane = int(fast_div(uint(e), p.div_plane)), at = e - plane * depth * slice;
  int z = int(fast_div(uint(at), p.div_slice)), r = at - z * slice;
  int y = int(fast_div(uint(r), p.div_row)), x = r - y * row;
  vec4 v;
  ivec4 arg;
  [[unroll]] for (int j = 0; j < W; ++j) {
    if (j > 0 && ++x == row) {  // carried, not divided again (fast_div() three times cost more)
      x = 0;
      if (++y == height) {
        y = 0;
        if (++z == depth) z = 0, ++plane;
      }
    }
    if (BACKWARD) v[j] = window_grad(plane * p.od * p.oh * p.ow, z, y, x);
    else window_max(plane * p.id * p.ih * p.iw, z, y, x, v[j], arg[j]);
  }
  if (X4) {
    if (!BACKWARD) argmax4[p.arg_off + i] = arg;
    dst4[p.dst_off + i] = v;
  } else {
    if (!BACKWARD) argmax[p.arg_off + i] = arg.x;
    dst[p.dst_off + i] = v.x;
  }
}
