// The GEMM core for CPU Vulkan devices (lavapipe), included by gemm_texel.comp (plain) and
// conv_texel.comp (IMPLICIT, convolutions). Each invocation owns a TM x 4TG block of C; A and
// B are read as vec4 through uniform texel buffers, which lavapipe loads on a vectorised path
// (storage-buffer loads are scalarised per lane), and there is no shared memory or barrier,
// which cost more than they save there. DESIGN.md section 3.
// Needs lda, ldb, a_off and b_off multiples of 4 (the host pads operands that are not); any
// M, N, K. Lanes of a subgroup run along N so their B reads are contiguous, or, with LANES_K,
// along K.
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "store64.glsl"
#include "common.glsl"
#include "gemm_push.glsl"
layout(local_size_x_id = 0, local_size_y_id = 1) in;
layout(constant_id = 2) const bool TRANS_A = false;
layout(constant_id = 3) const bool TRANS_B = false;
layout(binding = 0) uniform samplerBuffer A;
layout(binding = 1) uniform samplerBuffer B;
layout(binding = 2) buffer Cbuf { float C[]; };
layout(binding = 2) buffer Cbuf4 { vec4 C4[]; };
WORDS_VIEW(2, Cbuf8, C8)
WIDE_WORDS_VIEW(2, Cbuf16, C16)
#include "gemm_maps.glsl"

// The register block: TM rows x 4 TG columns of C per invocation. Larger than the register
// file, but on lavapipe the spilled accumulators cost less than the texel gathers a bigger
// block saves: 32 x 32 measured fastest here, then 32 x 16 (bench/RESULTS.md).
layout(constant_id = 4) const int TM = 32;  // a multiple of 4 with TRANS_A, else also 1 or 2
const int TM4 = (TM + 3) / 4;  // texels of a column of A's rows with TRANS_A
layout(constant_id = 5) const int TG = 4;
// LANES_K: the lanes along x (a whole subgroup: the host takes it only where the workgroup's
// x is the subgroup size) share their rows and columns and split K, lane lx taking steps lx,
// lx + wx, ... (runs of steps with TAP_STEPS); their sums meet by subgroupAdd before the
// stores. For products of a few columns and a long K (a linear layer's batch of 22, a
// convolution at batch 1 on 2^3): lanes along N computed columns past N, and a block's rows
// of A, K apart, were each read a texel at a time; lanes along K read consecutive texels of
// each row.
layout(constant_id = 12) const bool LANES_K = false;
// C_VEC4: C is dense in whole vec4s (no grid map; N, c_off and the slices' stride multiples of
// 4, which the host checks), or its grid map puts each group of four columns side by side from
// a multiple of 4 (conv.cpp's vec4_groups: a pointwise convolution, a forward not interleaved
// whose output rows are whole texels), so each group of four columns is stored as one vec4:
// storage stores go lane by lane on llvmpipe, and a weight pass over few positions (K = 8) was
// its 256 MiB of scalar stores.
layout(constant_id = 13) const bool C_VEC4 = false;
// C_PAIRS (with C_VEC4, without LANES_K, TG even): an invocation's groups 2h and 2h + 1 are
// neighbours, their vec4s stored as one pair (store64.glsl's STORE_VEC4_PAIR); N and c_off are
// multiples of 8 (the host checks). The paper decoder's weight pass: a median 97.0 -> 84.8 ms
// (bench/RESULTS.md, 2026-12-21).
layout(constant_id = 19) const bool C_PAIRS = false;

// What store_c() stores, for the four columns of C's vec4 idx (C_VEC4).
vec4 c_value4(int idx, int m, vec4 v) {
  const vec4 prior = READS_C && p.beta != 0.0 ? p.beta * C4[idx] : vec4(0);
  vec4 r = fma(vec4(p.alpha), v, prior);
#ifdef IMPLICIT
  if (HAS_BIAS) r += bias[p.bias_off + m];
#endif
  return r;
}
// store_c() for the four columns from col (C_VEC4), or with C_PAIRS the eight.
void store_c4(int col, int m, vec4 v) {
  const int idx = (col + m * row_stride()) / 4;
  STORE_VEC4(C8, C4, idx, c_value4(idx, m, v));
}
void store_c8(int col, int m, vec4 v, vec4 w) {
  const int idx = (col + m * row_stride()) / 4;
  STORE_VEC4_PAIR(C16, C4, idx, c_value4(idx, m, v), c_value4(idx + 1, m, w));
}

// The texel index of A texel t of step j, at texel s (k = 4 s) of op(B); a macro, as arrays
// passed to functions come out of glslang as invalid SPIR-V once their sizes are specialization
// constants.
#define A_TEXEL(t) (a_offset() / 4 + (TRANS_A ? min(k + (t) / TM4, p.K - 1) * lda4 + acol[(t) % TM4] : arow[t] + (A_DENSE ? j : s)))

void main() {
  const int lx = int(gl_LocalInvocationID.x), ly = int(gl_LocalInvocationID.y);
  const int wx = int(gl_WorkGroupSize.x);
  const int m0 = int(gl_WorkGroupID.y * gl_WorkGroupSize.y) * TM + ly * TM;
  const int lanes_n = LANES_K ? 1 : wx, lane_n = LANES_K ? 0 : lx;  // lanes and this lane along N
  const int n0 = int(gl_WorkGroupID.x) * lanes_n * 4 * TG;
  const int lda4 = p.lda / 4, ldb4 = p.ldb / 4;
  // Rows of invocations wholly past M have nothing to store (lavapipe runs each row of 8
  // lanes as its own SIMD batch, so returning saves the whole batch).
  if (m0 >= p.M) return;

  // Load addresses, clamped into the matrices: rows and columns past M and N only feed
  // results that are never stored.
  int arow[TM];  // !TRANS_A: texel of (m_i, 0)
  int acol[TM4];  // TRANS_A: texel column of rows m0 + 4j .. m0 + 4j + 3
  [[unroll]] for (int i = 0; i < TM; ++i) arow[i] = min(m0 + i, p.M - 1) * lda4;
  [[unroll]] for (int j = 0; j < TM4; ++j) acol[j] = min(m0 / 4 + j, (p.M - 1) / 4);
  int ncol[TG];  // first column of each group
  [[unroll]] for (int g = 0; g < TG; ++g)
    ncol[g] = n0 + (C_PAIRS ? (g / 2) * lanes_n * 8 + lane_n * 8 + (g % 2) * 4 : g * lanes_n * 4 + lane_n * 4);
  int bcol[TG];     // !TRANS_B: texel column of the group
  int brow[TG][4];  // TRANS_B: texel of (n, 0) for each column of the group
  [[unroll]] for (int g = 0; g < TG; ++g) {
    bcol[g] = b_texel_column(min(ncol[g] / 4, (p.N - 1) / 4));
    [[unroll]] for (int q = 0; q < 4; ++q) brow[g][q] = B_START(min(ncol[g] + q, p.N - 1), ldb4);
  }

  vec4 acc[TM][TG];
  [[unroll]] for (int i = 0; i < TM; ++i)[[unroll]] for (int g = 0; g < TG; ++g) acc[i][g] = vec4(0);

  // Lanes along K take every wx-th step or, with TAP_STEPS (gemm_maps.glsl), every wx-th run of
  // TAP_STEPS steps, one channel's taps, unrolled so that step r's taps are known here.
  const int j_end = step_end(), run = TAP_STEPS > 0 ? TAP_STEPS : 1;
  for (int j0 = step_begin() + (LANES_K ? lx * run : 0); j0 < j_end; j0 += (LANES_K ? wx : 1) * run)
  [[unroll]] for (int r = 0; r < run; ++r) {
    const int j = j0 + r, s = step_texel(j), k = 4 * s;
    vec4 a[TM];     // a[i][c] = op(A)[m_i][k + c]
    vec4 b[4][TG];  // b[c][g] = op(B)[k + c][group g]
    // The TM A texels of this step: row t's (k..k+3) without TRANS_A; with it, row
    // k + t / TM4 of the stored K x M matrix, columns m0 + 4 (t % TM4) .. + 3.
    vec4 at[TM];
    [[unroll]] for (int t = 0; t < TM; ++t) at[t] = texelFetch(A, A_TEXEL(t));
    if (!TRANS_A) {
      [[unroll]] for (int i = 0; i < TM; ++i) a[i] = at[i];
    } else {
      [[unroll]] for (int c = 0; c < 4; ++c)[[unroll]] for (int j = 0; j < TM4; ++j) {
        vec4 t = at[c * TM4 + j];
        a[4 * j][c] = t.x;
        a[4 * j + 1][c] = t.y;
        a[4 * j + 2][c] = t.z;
        a[4 * j + 3][c] = t.w;
      }
    }
    if (!TRANS_B) {
      [[unroll]] for (int c = 0; c < 4; ++c) {
        const int kr = B_START(min(k + c, p.K - 1), ldb4);
        [[unroll]] for (int g = 0; g < TG; ++g) b[c][g] = texelFetch(B, p.b_off / 4 + kr + bcol[g]);
      }
    } else {
      [[unroll]] for (int g = 0; g < TG; ++g)[[unroll]] for (int q = 0; q < 4; ++q) {
        vec4 t = texelFetch(B, p.b_off / 4 + brow[g][q] + s);
        b[0][g][q] = t.x;
        b[1][g][q] = t.y;
        b[2][g][q] = t.z;
        b[3][g][q] = t.w;
      }
    }
    if (k + 4 > p.K) {
      // The last, partial step: what lies past K is padding or another row; zero it by
      // selection (a multiply would keep a NaN there).
      [[unroll]] for (int c = 0; c < 4; ++c) {
        if (k + c >= p.K) {
          [[unroll]] for (int i = 0; i < TM; ++i) a[i][c] = 0.0;
          [[unroll]] for (int g = 0; g < TG; ++g) b[c][g] = vec4(0);
        }
      }
    }
    [[unroll]] for (int c = 0; c < 4; ++c)[[unroll]] for (int i = 0; i < TM; ++i)[[unroll]] for (int g = 0; g < TG; ++g) {
      if (!REACH) {
        acc[i][g] = fma(vec4(a[i][c]), b[c][g], acc[i][g]);
      } else {  // the products that land inside, only (gemm_maps.glsl): taps along M, K or N
        [[unroll]] for (int q = 0; q < 4; ++q)
          if (reaches(r, c, i, 4 * g + q)) acc[i][g][q] = fma(a[i][c], b[c][g][q], acc[i][g][q]);
      }
    }
  }

  if (LANES_K) {
    [[unroll]] for (int i = 0; i < TM; ++i)[[unroll]] for (int g = 0; g < TG; ++g) acc[i][g] = subgroupAdd(acc[i][g]);
  }

  int col[TG][4];
  [[unroll]] for (int g = 0; g < TG; ++g)[[unroll]] for (int q = 0; q < 4; ++q) {
    const int n = ncol[g] + q;
    col[g][q] = n < p.N ? column_offset(n) : -1;
  }
  // Row i's stores from SUMS[i][g]: a vec4 per group (C_VEC4) or pair of groups (C_PAIRS), else
  // an element per column.
#define STORE_ROW(i, SUMS)                                                           \
  {                                                                                  \
    const int m = m0 + (i);                                                          \
    if (m >= p.M) break;                                                             \
    [[unroll]] for (int g = 0; g < TG; ++g) {                                        \
      if (C_PAIRS) {                                                                 \
        if (g % 2 == 0 && col[g][0] >= 0) store_c8(col[g][0], m, SUMS[i][g], SUMS[i][g + 1]); \
      } else if (C_VEC4) {                                                           \
        if (col[g][0] >= 0) store_c4(col[g][0], m, SUMS[i][g]);                      \
      } else {                                                                       \
        [[unroll]] for (int q = 0; q < 4; ++q)                                       \
          if (col[g][q] >= 0) store_c(col[g][q], m, SUMS[i][g][q]);                  \
      }                                                                              \
    }                                                                                \
  }
  if (C_VEC4 && !LANES_K) {
    // A dense C's vec4 stores (the weight passes, a scatter's columns) stay unrolled: a weight
    // pass's K is a few steps, so its stores are most of its time, and a loop's indexed reads of
    // the sums cost them 20-40% (bench/RESULTS.md).
    [[unroll]] for (int i = 0; i < TM; ++i) STORE_ROW(i, acc)
  } else {
    // The others' stores run as a loop over rows: unrolled, the TM x 4 TG element stores (each
    // a lane-by-lane loop on llvmpipe) were nine tenths of a grid-stored pass's code, half of
    // its compile time and, through the instruction cache, 10-25% of its run time. The loop
    // reads a copy of the sums: indexing acc itself by the loop's counter took acc out of
    // registers in the K loop (ten times slower). Every lane of LANES_K holds the sums: lane lx
    // stores rows lx, lx + wx, ...
    vec4 sums[TM][TG];
    [[unroll]] for (int i = 0; i < TM; ++i)[[unroll]] for (int g = 0; g < TG; ++g) sums[i][g] = acc[i][g];
    [[dont_unroll]] for (int i = LANES_K ? lx : 0; i < TM; i += LANES_K ? wx : 1) STORE_ROW(i, sums)
  }
}
