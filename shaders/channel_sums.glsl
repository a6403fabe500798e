// Per-channel sums over the batch and space of N x C x S tensors (a, and for MODE 2 b and y),
// shared by channel_reduce.comp and batchnorm_apply.comp's per-channel plan. The including
// shader declares the spec constants VEC4 and ACT, includes activation.glsl first, and leaves
// bindings 0-5 to the tensors below. An invocation sums texels (elements without VEC4) lane,
// lane + L, ... of each of channel c's planes; `m` is what MODE 1 and 2 subtract from a:
//   MODE 0: (sum a, 0)
//   MODE 1: (sum (a - m), sum (a - m)^2)   (shifted sums stay accurate when the mean is large
//                                           against the spread: m is the channel's first element)
//   MODE 2: (sum g, sum g (a - m)), g = b, or b act'(y) with ACT (y the saved output of the
//           activation that followed a batch norm: its backward fused in; m is the mean)
// With VEC4, a plane (n, c) of a size that is not a multiple of 4 shares its first and last
// texels with its neighbours: their elements outside the plane are masked out.
layout(binding = 0) readonly buffer A { float a[]; };
layout(binding = 1) readonly buffer B { float b[]; };
layout(binding = 2) readonly buffer Y { float y[]; };
layout(binding = 3) uniform samplerBuffer a4;
layout(binding = 4) uniform samplerBuffer b4;
layout(binding = 5) uniform samplerBuffer y4;
// The tensors' element offsets (a4, b4 and y4 in their texel views), their shape, and the
// activation's parameter (kernels/reduce.hpp's ChannelSpan).
struct ChannelSpan {
  int batch, channels, spatial;
  int a_off, b_off, y_off, a4_off, b4_off, y4_off;
  float param;
};

vec2 channel_sums(int mode, ChannelSpan s, int c, int lane, int lanes, float m) {
  vec4 acc0 = vec4(0), acc1 = vec4(0);
  const int w = VEC4 ? 4 : 1;
  for (int n = 0; n < s.batch; ++n) {
    const int first = (n * s.channels + c) * s.spatial;  // the plane's first element
    const int end = (first + s.spatial + w - 1) / w;
    for (int t = first / w + lane; t < end; t += lanes) {
      vec4 av = VEC4 ? texelFetch(a4, s.a4_off / 4 + t) : vec4(a[s.a_off + t], m, m, m);
      vec4 bv = vec4(0);
      if (mode == 2) {
        bv = VEC4 ? texelFetch(b4, s.b4_off / 4 + t) : vec4(b[s.b_off + t], 0, 0, 0);
        if (ACT != 0) {
          const vec4 yv = VEC4 ? texelFetch(y4, s.y4_off / 4 + t) : vec4(y[s.y_off + t]);
          [[unroll]] for (int j = 0; j < 4; ++j) bv[j] *= act_grad(ACT, yv[j], s.param);
        }
      }
      if (VEC4 && s.spatial % 4 != 0)  // by selection: what lies outside may be any bits
        [[unroll]] for (int j = 0; j < 4; ++j) {
          const bool outside = 4 * t + j < first || 4 * t + j >= first + s.spatial;
          av[j] = outside ? m : av[j];  // m: adds 0 in every mode (m = 0 in mode 0)
          bv[j] = outside ? 0.0 : bv[j];
        }
      if (mode == 0) acc0 += av;  // m = 0: the scalar path's padding lanes add nothing
      else if (mode == 1) {
        acc0 += av - m;
        acc1 += (av - m) * (av - m);
      } else {
        acc0 += bv;
        acc1 += bv * (av - m);
      }
    }
  }
  return vec2(dot(acc0, vec4(1)), dot(acc1, vec4(1)));
}

// MODE 1's sums divided by their count, t = (E[a - m], E[(a - m)^2]), as (mean, biased variance).
vec2 channel_moments(vec2 t, float m) {
  return vec2(m + t.x, max(t.y - t.x * t.x, 0.0));
}
