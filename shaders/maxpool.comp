#version 450
#extension GL_GOOGLE_include_directive : require
// Max pooling over N x C x D x H x W (D = 1 for 2-D), PyTorch's semantics: padding counts as
// -inf, the first maximum in window order wins, and its flat input index is kept (as int
// bits in a float tensor) for the backward. The backward gathers rather than scatters: each
// input sums the gradients of the windows whose argmax it is, in a fixed order, so
// overlapping windows need no atomics and the result is deterministic.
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
layout(binding = 0) readonly buffer In { float src[]; };  // forward: x; backward: gy
layout(binding = 1) buffer Arg { int argmax[]; };        // per output: index into the input plane
layout(binding = 2) writeonly buffer Out { float dst[]; };  // forward: y; backward: gx
layout(push_constant) uniform Push {
  int total;  // elements of dst
  int id, ih, iw, od, oh, ow;
  int src_off, arg_off, dst_off;
  uvec2 div_plane, div_slice, div_row;  // by the dst plane, slice (h w) and row (w) sizes
} p;

void main() {
  const int i = int(flat_index());
  if (i >= p.total) return;
  if (BACKWARD && SCATTER) {  // i runs over the outputs
    const int plane = int(fast_div(uint(i), p.div_plane));
    dst[p.dst_off + plane * p.id * p.ih * p.iw + argmax[p.arg_off + i]] = src[p.src_off + i];
    return;
  }
  // dst coordinates: plane, z, y, x.
  const int plane = int(fast_div(uint(i), p.div_plane));
  const int at = i - plane * (BACKWARD ? p.id * p.ih * p.iw : p.od * p.oh * p.ow);
  const int z = int(fast_div(uint(at), p.div_slice));
  const int r = at - z * (BACKWARD ? p.ih * p.iw : p.oh * p.ow);
  const int y = int(fast_div(uint(r), p.div_row));
  const int x = r - y * (BACKWARD ? p.iw : p.ow);
  if (!BACKWARD) {
    const int base = p.src_off + plane * p.id * p.ih * p.iw;
    float best = -1.0 / 0.0;
    int best_at = -1;
    for (int kz = 0; kz < KD; ++kz) {
      const int iz = z * SD - PD + kz;
      if (iz < 0 || iz >= p.id) continue;
      for (int ky = 0; ky < KH; ++ky) {
        const int iy = y * SH - PH + ky;
        if (iy < 0 || iy >= p.ih) continue;
        for (int kx = 0; kx < KW; ++kx) {
          const int ix = x * SW - PW + kx;
          if (ix < 0 || ix >= p.iw) continue;
          const int a = (iz * p.ih + iy) * p.iw + ix;
          const float v = src[base + a];
          if (v > best || best_at < 0 || isnan(v)) {
            best = v;
            best_at = a;
            if (isnan(v)) break;
          }
        }
      }
    }
    argmax[p.arg_off + i] = best_at;
    dst[p.dst_off + i] = best;
    return;
  }
  // Windows o with o * s - pad <= z < o * s - pad + k (numerators kept non-negative).
  const int z0 = max(0, (z + PD - KD + SD) / SD), z1 = min(p.od - 1, (z + PD) / SD);
  const int y0 = max(0, (y + PH - KH + SH) / SH), y1 = min(p.oh - 1, (y + PH) / SH);
  const int x0 = max(0, (x + PW - KW + SW) / SW), x1 = min(p.ow - 1, (x + PW) / SW);
  const int obase = plane * p.od * p.oh * p.ow;
  float g = 0.0;
  for (int oz = z0; oz <= z1; ++oz)
    for (int oy = y0; oy <= y1; ++oy)
      for (int ox = x0; ox <= x1; ++ox) {
        const int o = obase + (oz * p.oh + oy) * p.ow + ox;
        if (argmax[p.arg_off + o] == at) g += src[p.src_off + o];
      }
  dst[p.dst_off + i] = g;
}
