#pragma once
// Convolutions (2-D and 3-D) and transposed 3-D convolutions with PyTorch's semantics: NCHW /
// NCDHW activations, weights OIHW / OIDHW (IODHW when transposed), any kernel, stride,
// padding, dilation and output padding. Forward, backward-data and backward-weight all run
// on the one implicit-GEMM core of the engine's GEMM (conv_texel / conv_tiled): the input is
// laid out once, zero-padded and split by stride phase (regrid.comp), so that each tap reads
// at a constant offset from its output's grid index; no im2col matrix is built. A stride s
// backward (and a transposed forward) runs as s^dims stride-1 correlations, one per phase, or
// as a scatter: one GEMM into every tap's contribution, summed by col2im.comp (where that
// intermediate is smaller: strided passes on small grids, and at stride 1 few input channels
// against many outputs, as the paper's first layer). At batch 1 the scatter and the weight
// pass read gy where it lies.
// A pointwise convolution (kernel 1, stride 1, no padding) on grids of whole texels needs no
// layout: on CPU devices its passes read x and gy where they lie.
// On CPU devices, a forward whose rows of outputs would leave texels part-empty (rows of 9, a
// grid of 1x1 at a small batch) gives each output point a column of its own, its K steps four
// x taps of the layout above (a kernel 4 wide) or four channels at one tap of a channels-last
// copy of the input.
// On CPU devices, grids small enough to unroll (the decoders' first layers from 2^3) take
// conv_small.comp for the weight pass and the backward-data instead: there K is the 8 output
// points, and the GEMM's blocks spent their time on padding, spills and stores.
//
// A Conv is planned once for its shapes (index tables and scratch made up front), so the
// passes record no allocation, only dispatches.
#include <array>
#include <memory>
#include <string>

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"
#include "kernels/gemm.hpp"

namespace nvs::kernels {

struct ConvSpec {
  int dims = 2;  // spatial axes: 2 (conv2d) or 3
  // Per axis (z, y, x); for dims 2 the z entries are ignored.
  std::array<int, 3> kernel{1, 1, 1}, stride{1, 1, 1}, padding{0, 0, 0}, dilation{1, 1, 1}, output_padding{0, 0, 0};
  bool transposed = false;

  static ConvSpec conv2d(int k, int s = 1, int p = 0, int d = 1);
  static ConvSpec conv3d(int k, int s = 1, int p = 0, int d = 1);
  static ConvSpec conv_transpose3d(int k, int s = 1, int p = 0, int output_padding = 0);
  std::string describe() const;  // "conv3d k4 s1 p2 d1"
};

class Conv {
 public:
  // input: N x C x (D x) H x W. Throws nvs::Error naming the op and the shapes when they do not
  // make a convolution (zero sizes, kernel larger than the padded input, bad output padding).
  Conv(Context& ctx, const ConvSpec& spec, const Shape& input, int64_t out_channels, GemmVariant variant = GemmVariant::Auto);
  ~Conv();
  Conv(Conv&&) noexcept;
  Conv& operator=(Conv&&) noexcept;

  const ConvSpec& spec() const;
  const Shape& input_shape() const;
  const Shape& output_shape() const;
  const Shape& weight_shape() const;  // Cout x Cin x k.. (Cin x Cout x k.. when transposed)
  double flops() const;               // multiply-adds x 2 of one pass (each pass costs the same)
  // The largest buffer any pass binds (activations, weight, the plan's scratch): what must fit
  // the device's maxStorageBufferRange. Callers split a batch into chunks that fit.
  uint64_t largest_binding_bytes() const;

  // y = conv(x, w) (+ bias, when defined).
  void forward(Recorder& rec, const Tensor& x, const Tensor& w, const Tensor& bias, const Tensor& y) const;
  // gx = dL/dx for gy = dL/dy.
  void backward_data(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& gx) const;
  // gw (and gbias, when defined) = dL/dw (dL/dbias), added to what is there when accumulate.
  // With `unchanged`, the caller promises that the tensor this plan last laid out for its
  // weight product (x of the last forward; for a transposed convolution, gy of the last
  // backward_data) has not been written since: when it is the same tensor the product reads
  // that layout again instead of making it anew (the layout pass costs about a third of a
  // small convolution on lavapipe).
  void backward_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, const Tensor& gbias,
                       bool accumulate = false, bool unchanged = false) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nvs::kernels
