#version 450
#extension GL_GOOGLE_include_directive : require
// Two passes of a convolution whose grids are small (kernels/conv.cpp's plan_small(): the
// decoders' first transposed convolutions from 2^3, seen as the convolution from 4^3 to 2^3),
// with q(o, t) = s o - p + d t the input point that output point o reads through tap t:
//   WEIGHT (MODE 0): gw[m][c][t] = sum over samples b and points o of gy[b][m][o] x[b][c][q(o, t)];
//   DATA (MODE 1):   gx[b][c][q] = sum over m and the (o, t) with q(o, t) = q of gy[b][m][o] w[m][c][t]
//                    (+ bias[c]): a convolution's backward-data, a transposed one's forward.
// There the texel GEMM's K is 8 points or its M x K weights are read for 8 columns: its blocks
// spent their time on the padding of its K steps, spilled accumulators and C's stores. Here an
// invocation holds what it reads of one channel c (a sample's x, or the taps of w[m][c]) and
// what it sums (every tap of a row m, or every input point of c) in registers, and every
// (o, t) pair is unrolled with the shape in specialization constants: each product that lands
// inside is computed once, the rest not at all (the paper decoder's first layer: 3.4 of 8).
// Lanes run along c, so gy's texels are the same for all of them.
#include "store64.glsl"
#include "common.glsl"
layout(local_size_x_id = 0, local_size_y_id = 1) in;
// Per axis (z, y, x): bits 0-3 kernel size, 4-7 stride, 8-11 padding, 12-15 dilation, 16-23
// the output grid's size, 24-31 the input grid's size.
layout(constant_id = 2) const uint AXIS_Z = 0x01010001u;
layout(constant_id = 3) const uint AXIS_Y = 0x01010001u;
layout(constant_id = 4) const uint AXIS_X = 0x01010001u;
layout(constant_id = 5) const int MODE = 0;
layout(constant_id = 6) const int TM = 16;            // WEIGHT: rows m an invocation
layout(constant_id = 7) const bool ONE_SAMPLE = true;  // WEIGHT at batch 1: x is loaded once, not per row
layout(constant_id = 8) const bool READS_C = false;    // WEIGHT: gw += (beta = 1), else gw =
layout(constant_id = 9) const bool HAS_BIAS = false;   // DATA

const int KZ = int(AXIS_Z & 15u), KY = int(AXIS_Y & 15u), KX = int(AXIS_X & 15u);
const int SZ = int((AXIS_Z >> 4) & 15u), SY = int((AXIS_Y >> 4) & 15u), SX = int((AXIS_X >> 4) & 15u);
const int PZ = int((AXIS_Z >> 8) & 15u), PY = int((AXIS_Y >> 8) & 15u), PX = int((AXIS_X >> 8) & 15u);
const int DZ = int((AXIS_Z >> 12) & 15u), DY = int((AXIS_Y >> 12) & 15u), DX = int((AXIS_X >> 12) & 15u);
const int OZ = int((AXIS_Z >> 16) & 255u), OY = int((AXIS_Y >> 16) & 255u), OX = int((AXIS_X >> 16) & 255u);
const int IZ = int(AXIS_Z >> 24), IY = int(AXIS_Y >> 24), IX = int(AXIS_X >> 24);
const int TAPS = KZ * KY * KX, POINTS = OZ * OY * OX, INPUTS = IZ * IY * IX;
// What an invocation reads of channel c, and sums: WEIGHT x's INPUTS and gw's TAPS; DATA w's
// TAPS and gx's INPUTS.
const int READ = MODE == 0 ? INPUTS : TAPS, SUM = MODE == 0 ? TAPS : INPUTS;

layout(binding = 0) uniform samplerBuffer R;   // WEIGHT: x (NCDHW); DATA: w (M x C x TAPS)
layout(binding = 1) uniform samplerBuffer GY;  // gy, NCDHW: a row is POINTS floats
layout(binding = 2) buffer Cbuf4 { vec4 C4[]; };
WIDE_WORDS_VIEW(2, Cbuf16, C16)
layout(binding = 3) readonly buffer Bias { float bias[]; };
layout(push_constant) uniform Push {
  int M, C, batch;
  int gy_rows, m_base;  // gy's channels a sample, and the first of this dispatch's rows M among them
  int r_off, gy_off, c_off, bias_off;  // element offsets: R's and gy's multiples of 4, c_off of 8
} p;

// sum[SUM] += every product of gy's row g[POINTS] and the channel read, rd[READ], that lands inside.
#define ADD_PRODUCTS(sum, g, rd)                                                                              \
  [[unroll]] for (int t = 0; t < TAPS; ++t) {                                                                 \
    const int tz = t / (KY * KX), ty = t / KX % KY, tx = t % KX;                                              \
    [[unroll]] for (int o = 0; o < POINTS; ++o) {                                                             \
      const int oz = o / (OY * OX), oy = o / OX % OY, ox = o % OX;                                            \
      const int qz = SZ * oz - PZ + DZ * tz, qy = SY * oy - PY + DY * ty, qx = SX * ox - PX + DX * tx;        \
      if (qz >= 0 && qz < IZ && qy >= 0 && qy < IY && qx >= 0 && qx < IX) {                                   \
        const int q = (qz * IY + qy) * IX + qx, r = MODE == 0 ? q : t, s = MODE == 0 ? t : q;                 \
        sum[s / 4][s % 4] = fma(g[o / 4][o % 4], rd[r / 4][r % 4], sum[s / 4][s % 4]);                        \
      }                                                                                                       \
    }                                                                                                         \
  }

void main() {
  const int c = int(gl_GlobalInvocationID.x);
  if (c >= p.C) return;
  vec4 rd[READ / 4], g[POINTS / 4], sum[SUM / 4];
  if (MODE == 1) {  // DATA: sample b = y, every row m
    const int b = int(gl_GlobalInvocationID.y);
    const float start = HAS_BIAS ? bias[p.bias_off + c] : 0.0;  // one load (a lane-by-lane loop on llvmpipe)
    [[unroll]] for (int j = 0; j < SUM / 4; ++j) sum[j] = vec4(start);
    [[dont_unroll]] for (int m = 0; m < p.M; ++m) {
      [[unroll]] for (int i = 0; i < POINTS / 4; ++i) g[i] = texelFetch(GY, p.gy_off / 4 + (b * p.gy_rows + m) * (POINTS / 4) + i);
      [[unroll]] for (int i = 0; i < READ / 4; ++i) rd[i] = texelFetch(R, p.r_off / 4 + (m * p.C + c) * (READ / 4) + i);
      ADD_PRODUCTS(sum, g, rd)
    }
    const int at = (p.c_off + (b * p.C + c) * SUM) / 4;
    // In pairs of vec4s (a loop over pairs: one in steps of two stayed a loop).
    [[unroll]] for (int h = 0; h < SUM / 8; ++h) STORE_VEC4_PAIR(C16, C4, at + 2 * h, sum[2 * h], sum[2 * h + 1]);
    return;
  }
  // WEIGHT: TM rows from m0 = y TM, each whole (all samples) and stored as it is done.
  const int m0 = int(gl_GlobalInvocationID.y) * TM;
  if (m0 >= p.M) return;
  if (ONE_SAMPLE) [[unroll]] for (int i = 0; i < READ / 4; ++i) rd[i] = texelFetch(R, p.r_off / 4 + c * (READ / 4) + i);
  [[dont_unroll]] for (int m = m0; m < min(m0 + TM, p.M); ++m) {
    [[unroll]] for (int j = 0; j < SUM / 4; ++j) sum[j] = vec4(0);
    for (int b = 0; b < p.batch; ++b) {
      if (!ONE_SAMPLE)
        [[unroll]] for (int i = 0; i < READ / 4; ++i) rd[i] = texelFetch(R, p.r_off / 4 + (b * p.C + c) * (READ / 4) + i);
      [[unroll]] for (int i = 0; i < POINTS / 4; ++i) g[i] = texelFetch(GY, p.gy_off / 4 + (b * p.gy_rows + p.m_base + m) * (POINTS / 4) + i);
      ADD_PRODUCTS(sum, g, rd)
    }
    const int at = (p.c_off + (m * p.C + c) * SUM) / 4;
    if (READS_C) [[unroll]] for (int j = 0; j < SUM / 4; ++j) sum[j] += C4[at + j];
    [[unroll]] for (int h = 0; h < SUM / 8; ++h) STORE_VEC4_PAIR(C16, C4, at + 2 * h, sum[2 * h], sum[2 * h + 1]);
  }
}
