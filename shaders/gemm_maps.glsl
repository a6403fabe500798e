// Index maps shared by the GEMM variants (gemm_push.glsl says what they mean). Plain GEMM:
// rows of op(B) at k * ldb, C dense. IMPLICIT (convolutions): the start of each row of op(B)
// (or of each column, with TRANS_B) comes from the table `tab`, in the unit the variant reads
// B in (texels for gemm_texel, floats for gemm_tiled), and C goes through the grid map.
#ifdef IMPLICIT
layout(binding = 3) readonly buffer Tab { int tab[]; };
layout(binding = 4) readonly buffer Bias { float bias[]; };
layout(constant_id = 7) const bool STORE_GRID = false;  // ids after the variants' own (0..6)
layout(constant_id = 8) const bool HAS_BIAS = false;
// The layout of op(B) puts four samples of the batch side by side at each grid point
// (regrid.comp's INTERLEAVE), so that every tap starts on a whole texel; such a pass that
// stores through the grid map is COMPACT.
layout(constant_id = 9) const bool INTERLEAVED = false;
// COMPACT (gemm_texel, with STORE_GRID): the pass computes only the column groups that hold a
// stored grid point (the padded grid has up to a quarter more points, at batch 1 up to four
// times as many): the table holds, after its K row starts, the texel column of op(B)'s rows
// where each group t = n / 4 reads, -1 for a group that stores nothing. Texel c is grid point
// c % g3 of samples 4 (c / g3) .. + 3 when INTERLEAVED, else columns 4c .. 4c + 3 of
// (sample, point), samples outer.
layout(constant_id = 14) const bool COMPACT = false;
// PHASED: the phases of a strided backward-data pass in one dispatch: phase z = gl_WorkGroupID.z
// has its own A, M x lda at a_off + z M lda, and its own table at z * phase_table, whose last
// three entries are its store map's `add` (z, y, x).
layout(constant_id = 10) const bool PHASED = false;
int table_base() { return PHASED ? int(gl_WorkGroupID.z) * p.phase_table : 0; }
#define B_START(i, ld) tab[table_base() + (i)]
int group_texel(int t) { return tab[table_base() + p.K + t]; }
int b_texel_column(int t) { return COMPACT ? max(group_texel(t), 0) : t; }
int a_offset() { return p.a_off + (PHASED ? int(gl_WorkGroupID.z) * p.M * p.lda : 0); }
int k_begin() { return PHASED ? 0 : int(gl_WorkGroupID.z) * p.k_chunk; }
int k_end() { return min(p.K, k_begin() + p.k_chunk); }
// K_LIST (gemm_texel, with TRANS_B: a convolution's weight pass, and with A_DENSE below a
// forward by output points): the K loop's steps of one texel (4 elements of K) run over a list in
// the table after the N column starts, its length first, k_chunk entries per slice of
// gl_WorkGroupID.z; the texels left out are zero in A.
layout(constant_id = 11) const bool K_LIST = false;
int step_begin() { return K_LIST ? int(gl_WorkGroupID.z) * p.k_chunk : k_begin() / 4; }
int step_end() { return K_LIST ? min(tab[p.N], step_begin() + p.k_chunk) : (k_end() + 3) / 4; }
int step_texel(int j) { return K_LIST ? tab[p.N + 1 + j] : j; }
// A_DENSE (with K_LIST): the list places op(B)'s texels only; A's texel of step j is its j-th
// (a forward by output points, conv.cpp's plan_point_columns(): A the weights in the list's
// order).
layout(constant_id = 21) const bool A_DENSE = false;
// REACH_Z, _Y, _X (gemm_texel; conv.cpp's plan_scatter, plan_forward_reach, plan): a product
// whose tap from its output point lands outside the input multiplies the input's zero padding
// (a forward, a weight pass) or is never read (a scatter's, by col2im.comp). Where the taps and
// points of a block's products are known when the pipeline is made, such products are not
// computed: with LANES_K, a block holding every column and the taps of its rows (a scatter:
// rows (channel, tap), whole runs of the taps) or of its steps (a forward, with TAP_STEPS); in
// a weight pass (K_LIST), along x only (REACH_X alone), the columns' taps and the steps' points.
// Per axis: bits 0-3 the kernel size k, 4-7 the output grid's size g, bit 8 + k' g + o set when
// tap k' from point o lands inside; 0: all computed. A scatter's columns are (sample, point); a
// forward's (COMPACT) four per row of the output box, those past g unstored.
layout(constant_id = 15) const uint REACH_Z = 0;
layout(constant_id = 16) const uint REACH_Y = 0;
layout(constant_id = 17) const uint REACH_X = 0;
// TAP_STEPS: K is (channel, tap) with taps a multiple of 4, TAP_STEPS = taps / 4 steps a
// channel; lanes along K take whole channels (gemm_texel.glsl).
layout(constant_id = 18) const int TAP_STEPS = 0;
const bool REACH = REACH_X != 0u;
int reach_size(uint axis, int shift) { return int((axis >> shift) & 15u); }
bool axis_reaches(uint axis, int tap, int point) { return ((axis >> (8 + tap * reach_size(axis, 4) + point)) & 1u) != 0u; }
// Whether the product of block row i, step element c (step r of a run) and block column n
// lands inside (with REACH). A weight pass (K_LIST) knows only the x axis: element c of a step
// is output point x = c (its texels start rows), column n tap x = n % kx (kx divides 4).
bool reaches(int r, int c, int i, int n) {
  const int ky = reach_size(REACH_Y, 0), kx = reach_size(REACH_X, 0), gy = reach_size(REACH_Y, 4), gx = reach_size(REACH_X, 4);
  if (K_LIST) return c < gx && axis_reaches(REACH_X, n % kx, c);
  int t = TAP_STEPS > 0 ? 4 * r + c : i;
  const int row = TAP_STEPS > 0 ? 4 : gx;  // columns a row of the output box
  const int point = n % (reach_size(REACH_Z, 4) * gy * row), x = point % row, y = point / row % gy, z = point / (row * gy);
  t %= reach_size(REACH_Z, 0) * ky * kx;
  return x < gx && axis_reaches(REACH_Z, t / (ky * kx), z) && axis_reaches(REACH_Y, t / kx % ky, y) && axis_reaches(REACH_X, t % kx, x);
}
#else
const bool REACH = false;
const int TAP_STEPS = 0;
bool reaches(int r, int c, int i, int n) { return true; }
#define B_START(i, ld) ((i) * (ld))
int b_texel_column(int t) { return t; }
int a_offset() { return p.a_off; }
int k_begin() { return 0; }
int k_end() { return p.K; }
int step_begin() { return 0; }
int step_end() { return (p.K + 3) / 4; }
int step_texel(int j) { return j; }
const bool A_DENSE = false;
#endif

// Where column n of C is stored: the offset of (0, n), rows a row_stride() apart; -1 when the
// grid map drops the column. Computed once per column, not per element: the grid map's
// divisions are lane-by-lane on CPU devices and made the stores the cost of short-K products.
int column_offset(int n) {
#ifdef IMPLICIT
  if (STORE_GRID) {
    int f = n;  // the column's (sample, point) index, samples outer
    if (COMPACT) {
      const int c = group_texel(n >> 2);
      if (c < 0) return -1;
      f = INTERLEAVED ? c : 4 * c + (n & 3);
    }
    int b = f / p.g3, r = f - b * p.g3;
    if (INTERLEAVED) b = 4 * b + (n & 3);
    if (b >= p.batch) return -1;
    const int z = r / p.g2;
    r -= z * p.g2;
    const int y = r / p.g1, x = r - y * p.g1;
    int add_z = p.add_z, add_y = p.add_y, add_x = p.add_x;
    if (PHASED) {
      const int at = table_base() + p.phase_table - 3;
      add_z = tab[at], add_y = tab[at + 1], add_x = tab[at + 2];
    }
    const int qz = z * p.mul_z + add_z, qy = y * p.mul_y + add_y, qx = x * p.mul_x + add_x;
    if (qz < 0 || qy < 0 || qx < 0 || qz >= p.lim_z || qy >= p.lim_y || qx >= p.lim_x) return -1;
    return p.c_off + b * p.ob + qz * p.oz + qy * p.oy + qx * p.ox;
  }
  return p.c_off + n + int(gl_WorkGroupID.z) * p.ob;
#else
  return p.c_off + n;
#endif
}
int row_stride() {
#ifdef IMPLICIT
  if (STORE_GRID) return p.om;
#endif
  return p.ldc;
}

// READS_C false: the host passes beta = 0, so the stores never read C. A read under a test of
// beta at run time still costs its lane-by-lane loop on llvmpipe, which runs both sides of a
// branch masked: 10-13% of the paper decoder's weight pass (bench/RESULTS.md, 2026-12-21).
// The id follows the variants' and the maps' own; true keeps the test (the plain GEMMs).
layout(constant_id = 20) const bool READS_C = true;
// C[m][n] = alpha * v + beta * C[m][n] (+ bias[m]) for the column at offset col >= 0 and row
// m < M. Needs C declared.
void store_c(int col, int m, float v) {
  const int idx = col + m * row_stride();
  const float prior = READS_C && p.beta != 0.0 ? p.beta * C[idx] : 0.0;
  float r = fma(p.alpha, v, prior);
#ifdef IMPLICIT
  if (HAS_BIAS) r += bias[p.bias_off + m];
#endif
  C[idx] = r;
}
