#pragma once
// CPU references (Eigen) for the kernels: the specification the device kernels are tested
// against, and the same-run baseline nvs-bench quotes.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace nvs::ref {

// Row-major C (M x N) = alpha * op(A) op(B) + beta * C, A stored M x K (K x M if ta), B stored
// K x N (N x K if tb).
void gemm(bool ta, bool tb, int M, int N, int K, float alpha, std::span<const float> A, std::span<const float> B, float beta,
          std::span<float> C);
double sum(std::span<const float> x);  // accumulated in double

// A convolution's geometry in PyTorch's terms, spatial axes z, y, x (z = 1 for 2-D):
// `image` is the larger side (the convolution's input, the transposed convolution's output),
// `cols` the smaller (the convolution's output).
struct ConvGeom {
  int64_t batch, image_channels, col_channels;
  std::array<int64_t, 3> image, cols, k, s, p, d;
};
// Convolution (image -> cols): x is batch x image_channels x image, w col_channels x
// image_channels x k, y batch x col_channels x cols. im2col + Eigen GEMM per sample.
void conv_forward(const ConvGeom& g, std::span<const float> x, std::span<const float> w, std::span<const float> bias,
                  std::span<float> y);
void conv_backward_data(const ConvGeom& g, std::span<const float> gy, std::span<const float> w, std::span<float> gx);
void conv_backward_weight(const ConvGeom& g, std::span<const float> x, std::span<const float> gy, std::span<float> gw,
                          std::span<float> gbias);
// Transposed convolution (cols -> image): x is batch x col_channels x cols, w col_channels x
// image_channels x k (PyTorch's in x out x k), y batch x image_channels x image.
void conv_transpose_forward(const ConvGeom& g, std::span<const float> x, std::span<const float> w, std::span<const float> bias,
                            std::span<float> y);
void conv_transpose_backward_data(const ConvGeom& g, std::span<const float> gy, std::span<const float> w, std::span<float> gx);
void conv_transpose_backward_weight(const ConvGeom& g, std::span<const float> x, std::span<const float> gy, std::span<float> gw,
                                    std::span<float> gbias);

}  // namespace nvs::ref
