#pragma once
// x.view(shape) as a layer: the same elements under another shape (the batch axis kept), no
// copy; the backward views the gradient back. Not a PyTorch module (no state_dict entry).
#include "trainer/model/layer.hpp"

namespace nvs::model {

class View : public Layer {
 public:
  // `shape` without the batch axis; its element count must equal the input's per sample.
  View(Context& ctx, const Shape& input, const Shape& shape);

  const Shape& output_shape() const override { return out_; }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  int module_count() const override { return 0; }

 private:
  Shape in_, out_;
  Tensor y_, gx_;
};

}  // namespace nvs::model
