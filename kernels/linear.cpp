#include "linear.hpp"

#include "dispatch.hpp"

namespace nvs::kernels {

// The 1 x 1 image a linear layer convolves, after checking the sizes in the layer's own terms.
static Shape linear_image(int64_t batch, int64_t in, int64_t out) {
  if (batch <= 0 || in <= 0 || out <= 0)
    fail("linear", "zero-sized layer: batch " + std::to_string(batch) + ", " + std::to_string(in) + " -> " + std::to_string(out));
  return {batch, in, 1, 1};
}

Linear::Linear(Context& ctx, int64_t batch, int64_t in_features, int64_t out_features, GemmVariant variant)
    : batch_(batch), in_(in_features), out_(out_features),
      conv_(ctx, ConvSpec::conv2d(1), linear_image(batch, in_features, out_features), out_features, variant) {}

Tensor Linear::image(const char* pass, const char* what, const Tensor& t, int64_t features) const {
  if (!t.defined()) fail(std::string("linear ") + pass, std::string(what) + " is undefined");
  if (t.shape() != Shape{batch_, features})
    fail(std::string("linear ") + pass, std::string(what) + " is " + shape_string(t.shape()) + ", expected " +
                                            shape_string({batch_, features}));
  return t.reshape({batch_, features, 1, 1});
}

Tensor Linear::weight(const char* pass, const Tensor& w) const {
  if (!w.defined() || w.shape() != Shape{out_, in_})
    fail(std::string("linear ") + pass, "weight is " + (w.defined() ? shape_string(w.shape()) : std::string("undefined")) +
                                            ", expected " + shape_string({out_, in_}));
  return w.reshape({out_, in_, 1, 1});
}

void Linear::forward(Recorder& rec, const Tensor& x, const Tensor& w, const Tensor& bias, const Tensor& y) const {
  conv_.forward(rec, image("forward", "input", x, in_), weight("forward", w), bias, image("forward", "output", y, out_));
}

void Linear::backward_data(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& gx) const {
  conv_.backward_data(rec, image("backward_data", "output gradient", gy, out_), weight("backward_data", w),
                      image("backward_data", "input gradient", gx, in_));
}

void Linear::backward_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, const Tensor& gbias,
                             bool accumulate) const {
  conv_.backward_weight(rec, image("backward_weight", "input", x, in_), image("backward_weight", "output gradient", gy, out_),
                        weight("backward_weight", gw), gbias, accumulate);
}

}  // namespace nvs::kernels
