#pragma once
// CPU references (Eigen) for the kernels: the specification the device kernels are tested
// against, and the same-run baseline nvs-bench quotes.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace nvs::kernels {
class Conv;
}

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
// The same three passes for a planned device convolution (transposed or not), on its shapes.
ConvGeom conv_geom(const kernels::Conv& c);
void conv_forward(const kernels::Conv& c, std::span<const float> x, std::span<const float> w, std::span<const float> bias,
                  std::span<float> y);
void conv_backward_data(const kernels::Conv& c, std::span<const float> gy, std::span<const float> w, std::span<float> gx);
void conv_backward_weight(const kernels::Conv& c, std::span<const float> x, std::span<const float> gy, std::span<float> gw,
                          std::span<float> gbias);

// Element-wise, normalisation, pooling, softmax, losses, optimizers (reference_ops.cpp), in
// double where a sum is involved. `act` codes as kernels::Act.
float act(int act, float x, float param);
float act_grad(int act, float saved, float param);  // from the output (the input for clamp)

struct BnResult {
  std::vector<float> y, mean, invstd;
};
// x is N x C x S; training uses batch statistics and updates running_*; eval uses them.
BnResult batchnorm_forward(std::span<const float> x, int64_t N, int64_t C, int64_t S, std::span<const float> gamma,
                           std::span<const float> beta, std::span<float> running_mean, std::span<float> running_var, bool training,
                           float eps = 1e-5f, float momentum = 0.1f);
// gx, dgamma, dbeta from gy at the batch norm's output, with the forward's mean / invstd.
void batchnorm_backward(std::span<const float> x, std::span<const float> gy, int64_t N, int64_t C, int64_t S,
                        std::span<const float> gamma, const BnResult& fwd, bool training, std::span<float> gx,
                        std::span<float> dgamma, std::span<float> dbeta);

struct PoolGeom {
  int64_t planes;
  std::array<int64_t, 3> in, out, k, s, p;
};
void maxpool_forward(const PoolGeom& g, std::span<const float> x, std::span<float> y, std::vector<int64_t>& argmax);
void maxpool_backward(const PoolGeom& g, std::span<const float> gy, const std::vector<int64_t>& argmax, std::span<float> gx);

void softmax(std::span<const float> x, int64_t outer, int64_t axis, int64_t inner, std::span<float> y);
void softmax_backward(std::span<const float> y, std::span<const float> gy, int64_t outer, int64_t axis, int64_t inner,
                      std::span<float> gx);

// The fused 3D-NVS loss and its gradients (in double); returns the loss.
double weighted_bce(std::span<const float> V, std::span<const float> p, std::span<const float> t, int64_t B, int64_t K, int64_t N,
                    float eps, std::span<float> dV, std::span<float> dp);
double bce(std::span<const float> r, std::span<const float> t, float eps, std::span<float> dr);
// counts[b][0][j], counts[b][1][j]: intersection and union at threshold j.
std::vector<float> iou_counts(std::span<const float> pred, std::span<const float> target, int64_t B,
                              const std::vector<float>& thresholds);

// One optimizer step on one buffer (torch.optim semantics); clip multiplies the gradient.
void adam_step(std::span<float> w, std::span<const float> g, std::span<float> m, std::span<float> v, int64_t step, float lr,
               float b1, float b2, float eps, float wd, float clip);
void sgd_step(std::span<float> w, std::span<const float> g, std::span<float> m, int64_t step, float lr, float momentum, float wd,
              float clip);

}  // namespace nvs::ref
