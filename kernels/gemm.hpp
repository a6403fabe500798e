#pragma once
// C = alpha * op(A) op(B) + beta * C on 2-D row-major tensors, op = optional transpose.
// Two variants, chosen per device when not forced: register-blocked with texel-buffer reads
// for CPU devices (lavapipe), shared-memory tiled for GPUs.
#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

enum class GemmVariant { Auto, Texel, Tiled };
GemmVariant gemm_variant_for(const DeviceProfile& p);
const char* gemm_variant_name(GemmVariant v);

// A is M x K (K x M when trans_a), B is K x N (N x K when trans_b), C is M x N.
void gemm(Recorder& rec, bool trans_a, bool trans_b, float alpha, const Tensor& A, const Tensor& B, float beta, const Tensor& C,
          GemmVariant variant = GemmVariant::Auto);

}  // namespace nvs::kernels
