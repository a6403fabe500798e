#pragma once
// Linear layers y = x W^T + b (PyTorch's nn.Linear: W is out x in), on the convolutions'
// implicit-GEMM core: a linear layer is a 1 x 1 convolution of a 1 x 1 image.
#include "kernels/conv.hpp"

namespace nvs::kernels {

class Linear {
 public:
  Linear(Context& ctx, int64_t batch, int64_t in_features, int64_t out_features, GemmVariant variant = GemmVariant::Auto);
  int64_t in_features() const { return in_; }
  int64_t out_features() const { return out_; }
  double flops() const { return conv_.flops(); }
  // x: batch x in, w: out x in, bias: out (optional), y: batch x out.
  void forward(Recorder& rec, const Tensor& x, const Tensor& w, const Tensor& bias, const Tensor& y) const;
  void backward_data(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& gx) const;
  void backward_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, const Tensor& gbias,
                       bool accumulate = false) const;

 private:
  Tensor image(const char* pass, const char* what, const Tensor& t, int64_t features) const;
  Tensor weight(const char* pass, const Tensor& w) const;
  int64_t batch_, in_, out_;
  Conv conv_;
};

}  // namespace nvs::kernels
