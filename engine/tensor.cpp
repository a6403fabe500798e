#include "tensor.hpp"

#include <cstring>

#include "context.hpp"
#include "error.hpp"

namespace nvs {

size_t dtype_size(DType) { return 4; }

std::string shape_string(const Shape& s) {
  std::string r;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i) r += 'x';
    r += std::to_string(s[i]);
  }
  return r.empty() ? "scalar" : r;
}

int64_t shape_numel(const Shape& s) {
  int64_t n = 1;
  for (int64_t d : s) n *= d;
  return n;
}

static void check_shape(const Shape& s) {
  if (s.empty() || s.size() > size_t(Tensor::kMaxDims))
    throw Error("tensor shape " + shape_string(s) + " must have 1 to 5 dimensions");
  for (int64_t d : s)
    if (d <= 0) throw Error("tensor shape " + shape_string(s) + " has a dimension that is not positive");
}

Tensor Tensor::empty(Context& ctx, Shape shape, DType dtype) {
  check_shape(shape);
  Tensor t;
  t.shape_ = std::move(shape);
  t.dtype_ = dtype;
  t.buffer_ = std::make_shared<Buffer>(ctx, t.bytes(), MemoryKind::Device);
  return t;
}

Tensor Tensor::from(Context& ctx, Shape shape, std::span<const float> values) {
  Tensor t = empty(ctx, std::move(shape));
  t.upload(values);
  return t;
}

int64_t Tensor::size(int axis) const {
  int a = axis < 0 ? axis + dims() : axis;
  if (a < 0 || a >= dims()) throw Error("axis " + std::to_string(axis) + " out of range for shape " + shape_string(shape_));
  return shape_[size_t(a)];
}

Tensor Tensor::slice(int64_t begin, int64_t end) const {
  if (begin < 0 || end > shape_[0] || begin >= end)
    throw Error("slice [" + std::to_string(begin) + ", " + std::to_string(end) + ") out of range for shape " + shape_string(shape_));
  Tensor t = *this;
  int64_t row = numel() / shape_[0];
  t.offset_ += uint64_t(begin * row) * dtype_size(dtype_);
  t.shape_[0] = end - begin;
  return t;
}

Tensor Tensor::reshape(Shape shape) const {
  int64_t known = 1, wild = -1;
  for (size_t i = 0; i < shape.size(); ++i) {
    if (shape[i] == -1) {
      if (wild >= 0) throw Error("reshape to " + shape_string(shape) + ": at most one dimension may be -1");
      wild = int64_t(i);
    } else {
      known *= shape[i];
    }
  }
  if (wild >= 0 && known > 0 && numel() % known == 0) shape[size_t(wild)] = numel() / known;
  check_shape(shape);
  if (shape_numel(shape) != numel())
    throw Error("cannot reshape " + shape_string(shape_) + " (" + std::to_string(numel()) + " elements) to " + shape_string(shape));
  Tensor t = *this;
  t.shape_ = std::move(shape);
  return t;
}

void Tensor::upload(std::span<const float> values) const {
  if (int64_t(values.size()) != numel())
    throw Error("upload of " + std::to_string(values.size()) + " values into a tensor of shape " + shape_string(shape_));
  if (void* p = buffer_->mapped()) {
    std::memcpy(static_cast<char*>(p) + offset_, values.data(), bytes());
    return;
  }
  Buffer staging(context(), bytes(), MemoryKind::Staging);
  std::memcpy(staging.mapped(), values.data(), bytes());
  context().copy_and_wait(staging, 0, *buffer_, offset_, bytes());
}

std::vector<float> Tensor::download() const {
  std::vector<float> out(static_cast<size_t>(numel()));
  if (const void* p = buffer_->mapped()) {
    std::memcpy(out.data(), static_cast<const char*>(p) + offset_, bytes());
    return out;
  }
  Buffer staging(context(), bytes(), MemoryKind::Staging);
  context().copy_and_wait(*buffer_, offset_, staging, 0, bytes());
  std::memcpy(out.data(), staging.mapped(), bytes());
  return out;
}

}  // namespace nvs
