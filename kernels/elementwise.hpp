#pragma once
// The first kernels: fill, copy, element-wise add / mul / axpy, and a sum reduction. Each
// records into a Recorder; shapes are checked before anything is recorded.
#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

void fill(Recorder& rec, const Tensor& dst, float value);
// dst = src; any shapes with the same element count.
void copy(Recorder& rec, const Tensor& src, const Tensor& dst);
// A rows x cols block with row lengths src_ld / dst_ld and element offsets; what lies past
// src_rows x src_cols is set to `pad`. The building block of slices, concatenation, padding.
struct Block2d {
  uint32_t rows, cols, src_rows, src_cols, src_ld, dst_ld, src_off, dst_off;
  float pad;
};
void copy2d(Recorder& rec, const Tensor& src, const Tensor& dst, const Block2d& b);
void add(Recorder& rec, const Tensor& x, const Tensor& y, const Tensor& z);  // z = x + y
void mul(Recorder& rec, const Tensor& x, const Tensor& y, const Tensor& z);  // z = x * y
void axpy(Recorder& rec, float a, const Tensor& x, const Tensor& y);         // y += a * x
// out (one element) = sum of x, in a fixed order. The first form allocates its scratch; the
// second takes sum_scratch_size(x.numel()) elements of it, for work planned in advance.
void sum(Recorder& rec, const Tensor& x, const Tensor& out);
int64_t sum_scratch_size(int64_t n);
void sum(Recorder& rec, const Tensor& x, const Tensor& out, const Tensor& scratch);
// out = sum of x * x, as sum() (same scratch).
void sum_of_squares(Recorder& rec, const Tensor& x, const Tensor& out, const Tensor& scratch);

}  // namespace nvs::kernels
