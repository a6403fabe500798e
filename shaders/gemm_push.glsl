// C = alpha * op(A) op(B) + beta * C, row-major. op(A) is M x K, op(B) is K x N, C is M x N;
// lda, ldb, ldc are the row lengths of A, B and C as stored; a_off, b_off, c_off the element
// offsets of their first elements in the bound ranges.
layout(push_constant) uniform Push {
  int M, N, K, lda, ldb, ldc;
  float alpha, beta;
  int a_off, b_off, c_off;
} p;
