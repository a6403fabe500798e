// The GEMM core for GPUs, included by gemm_tiled.comp (plain) and conv_tiled.comp (IMPLICIT): BM x BN tiles of C per workgroup, BK-deep slices of op(A) and op(B) staged in
// shared memory, each invocation accumulating a (BM / WY) x (BN / WX) block in registers.
// Any M, N, K, lda, ldb and offsets (loads are bounds-checked).
#include "common.glsl"
#include "gemm_push.glsl"
layout(local_size_x_id = 0, local_size_y_id = 1) in;  // WX, WY
layout(constant_id = 2) const bool TRANS_A = false;
layout(constant_id = 3) const bool TRANS_B = false;
layout(constant_id = 4) const int BM = 64;
layout(constant_id = 5) const int BN = 64;
layout(constant_id = 6) const int BK = 16;
layout(binding = 0) readonly buffer Abuf { float A[]; };
layout(binding = 1) readonly buffer Bbuf { float B[]; };
layout(binding = 2) buffer Cbuf { float C[]; };
#include "gemm_maps.glsl"

const int WX = int(gl_WorkGroupSize.x), WY = int(gl_WorkGroupSize.y);
const int RM = BM / WY, RN = BN / WX;  // register block per invocation
shared float As[BK][BM + 1];
shared float Bs[BK][BN + 1];

float load_a(int m, int k, int ke) {
  if (m >= p.M || k >= ke) return 0.0;
  return A[a_offset() + (TRANS_A ? k * p.lda + m : m * p.lda + k)];
}
float load_b(int k, int n, int ke) {
  if (k >= ke || n >= p.N) return 0.0;
  return B[p.b_off + (TRANS_B ? B_START(n, p.ldb) + k : B_START(k, p.ldb) + n)];
}

void main() {
  const int tx = int(gl_LocalInvocationID.x), ty = int(gl_LocalInvocationID.y);
  const int tid = ty * WX + tx, threads = WX * WY;
  const int m0 = int(gl_WorkGroupID.y) * BM, n0 = int(gl_WorkGroupID.x) * BN;
  float acc[RM][RN];
  [[unroll]] for (int i = 0; i < RM; ++i)[[unroll]] for (int j = 0; j < RN; ++j) acc[i][j] = 0.0;

  const int ke = k_end();
  for (int k0 = k_begin(); k0 < ke; k0 += BK) {
    for (int e = tid; e < BM * BK; e += threads) {
      // Consecutive invocations take consecutive addresses of the stored layout.
      int kk = TRANS_A ? e / BM : e % BK, mm = TRANS_A ? e % BM : e / BK;
      As[kk][mm] = load_a(m0 + mm, k0 + kk, ke);
    }
    for (int e = tid; e < BN * BK; e += threads) {
      int kk = TRANS_B ? e % BK : e / BN, nn = TRANS_B ? e / BK : e % BN;
      Bs[kk][nn] = load_b(k0 + kk, n0 + nn, ke);
    }
    barrier();
    [[unroll]] for (int kk = 0; kk < BK; ++kk) {
      float a[RM], b[RN];
      [[unroll]] for (int i = 0; i < RM; ++i) a[i] = As[kk][ty + i * WY];
      [[unroll]] for (int j = 0; j < RN; ++j) b[j] = Bs[kk][tx + j * WX];
      [[unroll]] for (int i = 0; i < RM; ++i)[[unroll]] for (int j = 0; j < RN; ++j) acc[i][j] = fma(a[i], b[j], acc[i][j]);
    }
    barrier();
  }
  int col[RN];
  [[unroll]] for (int j = 0; j < RN; ++j) {
    const int n = n0 + tx + j * WX;
    col[j] = n < p.N ? column_offset(n) : -1;
  }
  [[unroll]] for (int i = 0; i < RM; ++i) {
    const int m = m0 + ty + i * WY;
    [[unroll]] for (int j = 0; j < RN; ++j)
      if (m < p.M && col[j] >= 0) store_c(col[j], m, acc[i][j]);
  }
}
