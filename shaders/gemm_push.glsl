// C = alpha * op(A) op(B) + beta * C, row-major. op(A) is M x K, op(B) is K x N, C is M x N;
// lda, ldb, ldc are the row lengths of A, B and C as stored; a_off, b_off, c_off the element
// offsets of their first elements in the bound ranges.
//
// With IMPLICIT defined the same core is an implicit GEMM (convolutions): op(B) is not
// stored as a matrix but read through a table of row starts (gemm_maps.glsl), C may be
// scattered through a grid map into an NCDHW tensor, a bias may be added per row, and
// gl_WorkGroupID.z may split K into slices of k_chunk (a multiple of 64).
layout(push_constant) uniform Push {
  int M, N, K, lda, ldb, ldc;
  float alpha, beta;
  int a_off, b_off, c_off;
#ifdef IMPLICIT
  int k_chunk, bias_off;
  // The grid map: column n is grid point (b, z, y, x) of a batch of g3-point grids whose
  // planes hold g2 points and rows g1; it stores to coordinate q = grid * mul + add per axis
  // when 0 <= q < lim, at c_off + m * om + b * ob + qz * oz + qy * oy + qx * ox. Without
  // the grid map, ob is the stride between split-K slices of a dense C. With COMPACT
  // (gemm_maps.glsl) columns come in fours, each four a texel of op(B)'s layout listed in the
  // table: one grid point of samples 4j .. 4j + 3 (INTERLEAVED; those from `batch` on are
  // padding) or four consecutive columns of the batch of grids.
  int g3, g2, g1;
  int mul_z, mul_y, mul_x, add_z, add_y, add_x, lim_z, lim_y, lim_x;
  int om, ob, oz, oy, ox;
  int batch;
  int phase_table;  // PHASED (gemm_maps.glsl): ints between the phases' tables
#endif
} p;
