#pragma once
// CPU references (Eigen) for the kernels: the specification the device kernels are tested
// against, and the same-run baseline nvs-bench quotes.
#include <span>
#include <vector>

namespace nvs::ref {

// Row-major C (M x N) = alpha * op(A) op(B) + beta * C, A stored M x K (K x M if ta), B stored
// K x N (N x K if tb).
void gemm(bool ta, bool tb, int M, int N, int K, float alpha, std::span<const float> A, std::span<const float> B, float beta,
          std::span<float> C);
double sum(std::span<const float> x);  // accumulated in double

}  // namespace nvs::ref
