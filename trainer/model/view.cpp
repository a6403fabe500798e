#include "view.hpp"

#include "engine/error.hpp"

namespace nvs::model {

View::View(Context&, const Shape& input, const Shape& shape) : in_(input) {
  if (input.empty()) throw Error("View: an input without a batch axis");
  out_ = {input[0]};
  out_.insert(out_.end(), shape.begin(), shape.end());
  if (shape_numel(out_) != shape_numel(in_)) throw Error("View: " + shape_string(in_) + " cannot be viewed as " + shape_string(out_));
}

std::string View::describe() const { return "View(" + shape_string(in_) + " -> " + shape_string(out_) + ")"; }

const Tensor& View::forward(Recorder&, const Tensor& x) {
  check_shape(*this, "forward", "input", x, in_);
  y_ = x.reshape(out_);
  return y_;
}

const Tensor& View::backward(Recorder&, const Tensor& gy) {
  check_shape(*this, "backward", "output gradient", gy, out_);
  gx_ = gy.reshape(in_);
  return gx_;
}

}  // namespace nvs::model
