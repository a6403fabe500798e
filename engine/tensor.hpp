#pragma once
// fp32 tensors of up to 5 dimensions in device memory, row-major (NCHW / NCDHW). Views
// (a slice along the first axis, a reshape) share the storage and copy nothing.
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "memory.hpp"

namespace nvs {

enum class DType { F32 };  // room for F16 / BF16
size_t dtype_size(DType t);

using Shape = std::vector<int64_t>;
std::string shape_string(const Shape& s);  // "2x3x4"
int64_t shape_numel(const Shape& s);

class Tensor {
 public:
  static constexpr int kMaxDims = 5;
  Tensor() = default;
  // Uninitialised storage; throws nvs::Error on a bad shape or when memory runs out.
  static Tensor empty(Context& ctx, Shape shape, DType dtype = DType::F32);
  static Tensor from(Context& ctx, Shape shape, std::span<const float> values);

  bool defined() const { return buffer_ != nullptr; }
  const Shape& shape() const { return shape_; }
  int dims() const { return int(shape_.size()); }
  int64_t size(int axis) const;  // negative axes count from the end
  int64_t numel() const { return shape_numel(shape_); }
  DType dtype() const { return dtype_; }
  uint64_t bytes() const { return uint64_t(numel()) * dtype_size(dtype_); }
  uint64_t byte_offset() const { return offset_; }
  Context& context() const { return buffer_->context(); }
  const std::shared_ptr<Buffer>& buffer() const { return buffer_; }

  // Rows [begin, end) of the first axis.
  Tensor slice(int64_t begin, int64_t end) const;
  // Same elements, another shape; one dimension may be -1.
  Tensor reshape(Shape shape) const;

  // Host <-> device. The caller makes sure no submitted work is using the tensor.
  void upload(std::span<const float> values) const;
  std::vector<float> download() const;

  BufferRange range() const { return {buffer_, offset_, bytes()}; }

 private:
  std::shared_ptr<Buffer> buffer_;
  uint64_t offset_ = 0;  // bytes into the buffer
  Shape shape_;
  DType dtype_ = DType::F32;
};

}  // namespace nvs
