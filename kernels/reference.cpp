#include "reference.hpp"

#include <Eigen/Core>

namespace nvs::ref {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void gemm(bool ta, bool tb, int M, int N, int K, float alpha, std::span<const float> A, std::span<const float> B, float beta,
          std::span<float> C) {
  Eigen::Map<const RowMat> a(A.data(), ta ? K : M, ta ? M : K);
  Eigen::Map<const RowMat> b(B.data(), tb ? N : K, tb ? K : N);
  Eigen::Map<RowMat> c(C.data(), M, N);
  if (beta == 0.0f) c.setZero();
  else c *= beta;
  if (!ta && !tb) c.noalias() += alpha * a * b;
  else if (ta && !tb) c.noalias() += alpha * a.transpose() * b;
  else if (!ta && tb) c.noalias() += alpha * a * b.transpose();
  else c.noalias() += alpha * a.transpose() * b.transpose();
}

double sum(std::span<const float> x) {
  double s = 0;
  for (float v : x) s += v;
  return s;
}

}  // namespace nvs::ref
