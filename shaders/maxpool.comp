#version 450
#extension GL_GOOGLE_include_directive : require
// Max pooling over N x C x D x H x W (D = 1 for 2-D), PyTorch's semantics: padding counts as
// -inf, the first maximum in window order wins, and its flat input index is kept (as int
// bits in a float tensor) for the backward. The backward gathers rather than scatters: each
// input sums the gradients of the windows whose argmax it is, in a fixed order, so
// overlapping windows need no atomics and the result is deterministic.
#include "common.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool BACKWARD = false;
layout(binding = 0) readonly buffer In { float src[]; };  // forward: x; backward: gy
layout(binding = 1) buffer Arg { int argmax[]; };        // per output: index into the input plane
layout(binding = 2) writeonly buffer Out { float dst[]; };  // forward: y; backward: gx
layout(push_constant) uniform Push {
  int planes;  // N * C
  int id, ih, iw, od, oh, ow;
  int kd, kh, kw, sd, sh, sw, pd, ph, pw;
  int src_off, arg_off, dst_off;
} p;

void main() {
  const int i = int(flat_index());
  if (!BACKWARD) {
    const int osize = p.od * p.oh * p.ow;
    if (i >= p.planes * osize) return;
    const int plane = i / osize, o = i - plane * osize;
    const int oz = o / (p.oh * p.ow), oy = o / p.ow % p.oh, ox = o % p.ow;
    const int base = p.src_off + plane * p.id * p.ih * p.iw;
    float best = -1.0 / 0.0;
    int best_at = -1;
    for (int kz = 0; kz < p.kd; ++kz) {
      const int z = oz * p.sd - p.pd + kz;
      if (z < 0 || z >= p.id) continue;
      for (int ky = 0; ky < p.kh; ++ky) {
        const int y = oy * p.sh - p.ph + ky;
        if (y < 0 || y >= p.ih) continue;
        for (int kx = 0; kx < p.kw; ++kx) {
          const int x = ox * p.sw - p.pw + kx;
          if (x < 0 || x >= p.iw) continue;
          const int at = (z * p.ih + y) * p.iw + x;
          const float v = src[base + at];
          if (v > best || best_at < 0 || isnan(v)) {
            best = v;
            best_at = at;
            if (isnan(v)) break;
          }
        }
      }
    }
    argmax[p.arg_off + i] = best_at;
    dst[p.dst_off + i] = best;
    return;
  }
  const int isize = p.id * p.ih * p.iw;
  if (i >= p.planes * isize) return;
  const int plane = i / isize, at = i - plane * isize;
  const int z = at / (p.ih * p.iw), y = at / p.iw % p.ih, x = at % p.iw;
  // Windows o with o * s - pad <= z < o * s - pad + k.
  const int z0 = max(0, (z + p.pd - p.kd + p.sd) / p.sd), z1 = min(p.od - 1, (z + p.pd) / p.sd);
  const int y0 = max(0, (y + p.ph - p.kh + p.sh) / p.sh), y1 = min(p.oh - 1, (y + p.ph) / p.sh);
  const int x0 = max(0, (x + p.pw - p.kw + p.sw) / p.sw), x1 = min(p.ow - 1, (x + p.pw) / p.sw);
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
