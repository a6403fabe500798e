// CPU references for convolutions: im2col / col2im and Eigen GEMMs, one sample at a time.
#include <Eigen/Core>

#include "reference.hpp"

#include "conv.hpp"

namespace nvs::ref {

namespace {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Map = Eigen::Map<RowMat>;
using CMap = Eigen::Map<const RowMat>;

int64_t vol(const std::array<int64_t, 3>& a) { return a[0] * a[1] * a[2]; }

// Visits (row = (channel, tap), col = output position, image index or -1 when in padding).
template <class F>
void for_each_tap(const ConvGeom& g, F&& f) {
  const int64_t taps = vol(g.k), ncols = vol(g.cols);
  for (int64_t c = 0; c < g.image_channels; ++c)
    for (int64_t t = 0; t < taps; ++t) {
      const int64_t kz = t / (g.k[1] * g.k[2]), ky = t / g.k[2] % g.k[1], kx = t % g.k[2];
      const int64_t row = c * taps + t;
      for (int64_t o = 0; o < ncols; ++o) {
        const int64_t oz = o / (g.cols[1] * g.cols[2]), oy = o / g.cols[2] % g.cols[1], ox = o % g.cols[2];
        const int64_t iz = oz * g.s[0] - g.p[0] + kz * g.d[0], iy = oy * g.s[1] - g.p[1] + ky * g.d[1],
                      ix = ox * g.s[2] - g.p[2] + kx * g.d[2];
        const bool inside = iz >= 0 && iy >= 0 && ix >= 0 && iz < g.image[0] && iy < g.image[1] && ix < g.image[2];
        f(row * ncols + o, inside ? c * vol(g.image) + (iz * g.image[1] + iy) * g.image[2] + ix : -1);
      }
    }
}

RowMat im2col(const ConvGeom& g, const float* image) {
  RowMat cols(g.image_channels * vol(g.k), vol(g.cols));
  float* out = cols.data();
  for_each_tap(g, [&](int64_t i, int64_t src) { out[i] = src < 0 ? 0.0f : image[src]; });
  return cols;
}

void col2im(const ConvGeom& g, const RowMat& cols, float* image) {
  std::fill(image, image + g.image_channels * vol(g.image), 0.0f);
  const float* in = cols.data();
  for_each_tap(g, [&](int64_t i, int64_t dst) {
    if (dst >= 0) image[dst] += in[i];
  });
}

void add_bias(std::span<const float> bias, int64_t channels, int64_t spatial, float* y) {
  if (bias.empty()) return;
  for (int64_t c = 0; c < channels; ++c)
    for (int64_t s = 0; s < spatial; ++s) y[c * spatial + s] += bias[size_t(c)];
}

void sum_bias(std::span<float> gbias, int64_t channels, int64_t spatial, const float* gy) {
  if (gbias.empty()) return;
  for (int64_t c = 0; c < channels; ++c)
    for (int64_t s = 0; s < spatial; ++s) gbias[size_t(c)] += gy[c * spatial + s];
}

}  // namespace

void conv_forward(const ConvGeom& g, std::span<const float> x, std::span<const float> w, std::span<const float> bias,
                  std::span<float> y) {
  const int64_t K = g.image_channels * vol(g.k);
  CMap W(w.data(), g.col_channels, K);
  for (int64_t b = 0; b < g.batch; ++b) {
    float* yb = y.data() + b * g.col_channels * vol(g.cols);
    Map(yb, g.col_channels, vol(g.cols)).noalias() = W * im2col(g, x.data() + b * g.image_channels * vol(g.image));
    add_bias(bias, g.col_channels, vol(g.cols), yb);
  }
}

void conv_backward_data(const ConvGeom& g, std::span<const float> gy, std::span<const float> w, std::span<float> gx) {
  CMap W(w.data(), g.col_channels, g.image_channels * vol(g.k));
  for (int64_t b = 0; b < g.batch; ++b) {
    RowMat cols = W.transpose() * CMap(gy.data() + b * g.col_channels * vol(g.cols), g.col_channels, vol(g.cols));
    col2im(g, cols, gx.data() + b * g.image_channels * vol(g.image));
  }
}

void conv_backward_weight(const ConvGeom& g, std::span<const float> x, std::span<const float> gy, std::span<float> gw,
                          std::span<float> gbias) {
  Map GW(gw.data(), g.col_channels, g.image_channels * vol(g.k));
  GW.setZero();
  std::fill(gbias.begin(), gbias.end(), 0.0f);
  for (int64_t b = 0; b < g.batch; ++b) {
    const float* gyb = gy.data() + b * g.col_channels * vol(g.cols);
    GW.noalias() += CMap(gyb, g.col_channels, vol(g.cols)) * im2col(g, x.data() + b * g.image_channels * vol(g.image)).transpose();
    sum_bias(gbias, g.col_channels, vol(g.cols), gyb);
  }
}

void conv_transpose_forward(const ConvGeom& g, std::span<const float> x, std::span<const float> w, std::span<const float> bias,
                            std::span<float> y) {
  CMap W(w.data(), g.col_channels, g.image_channels * vol(g.k));
  for (int64_t b = 0; b < g.batch; ++b) {
    RowMat cols = W.transpose() * CMap(x.data() + b * g.col_channels * vol(g.cols), g.col_channels, vol(g.cols));
    float* yb = y.data() + b * g.image_channels * vol(g.image);
    col2im(g, cols, yb);
    add_bias(bias, g.image_channels, vol(g.image), yb);
  }
}

void conv_transpose_backward_data(const ConvGeom& g, std::span<const float> gy, std::span<const float> w, std::span<float> gx) {
  CMap W(w.data(), g.col_channels, g.image_channels * vol(g.k));
  for (int64_t b = 0; b < g.batch; ++b)
    Map(gx.data() + b * g.col_channels * vol(g.cols), g.col_channels, vol(g.cols)).noalias() =
        W * im2col(g, gy.data() + b * g.image_channels * vol(g.image));
}

void conv_transpose_backward_weight(const ConvGeom& g, std::span<const float> x, std::span<const float> gy, std::span<float> gw,
                                    std::span<float> gbias) {
  Map GW(gw.data(), g.col_channels, g.image_channels * vol(g.k));
  GW.setZero();
  std::fill(gbias.begin(), gbias.end(), 0.0f);
  for (int64_t b = 0; b < g.batch; ++b) {
    const float* gyb = gy.data() + b * g.image_channels * vol(g.image);
    GW.noalias() += CMap(x.data() + b * g.col_channels * vol(g.cols), g.col_channels, vol(g.cols)) * im2col(g, gyb).transpose();
    sum_bias(gbias, g.image_channels, vol(g.image), gyb);
  }
}

ConvGeom conv_geom(const kernels::Conv& c) {
  const Shape &in = c.input_shape(), &out = c.output_shape();
  const kernels::ConvSpec& s = c.spec();
  const Shape& image = s.transposed ? out : in;
  const Shape& cols = s.transposed ? in : out;
  ConvGeom g{in[0], image[1], cols[1], {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}};
  for (int a = 3 - s.dims; a < 3; ++a) {
    const size_t i = size_t(2 + a - (3 - s.dims));
    g.image[a] = image[i], g.cols[a] = cols[i], g.k[a] = s.kernel[a], g.s[a] = s.stride[a], g.p[a] = s.padding[a];
    g.d[a] = s.dilation[a];
  }
  return g;
}

void conv_forward(const kernels::Conv& c, std::span<const float> x, std::span<const float> w, std::span<const float> bias,
                  std::span<float> y) {
  c.spec().transposed ? conv_transpose_forward(conv_geom(c), x, w, bias, y) : conv_forward(conv_geom(c), x, w, bias, y);
}

void conv_backward_data(const kernels::Conv& c, std::span<const float> gy, std::span<const float> w, std::span<float> gx) {
  c.spec().transposed ? conv_transpose_backward_data(conv_geom(c), gy, w, gx) : conv_backward_data(conv_geom(c), gy, w, gx);
}

void conv_backward_weight(const kernels::Conv& c, std::span<const float> x, std::span<const float> gy, std::span<float> gw,
                          std::span<float> gbias) {
  c.spec().transposed ? conv_transpose_backward_weight(conv_geom(c), x, gy, gw, gbias)
                      : conv_backward_weight(conv_geom(c), x, gy, gw, gbias);
}

}  // namespace nvs::ref
