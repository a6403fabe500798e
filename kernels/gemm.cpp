#include "gemm.hpp"

#include "dispatch.hpp"
#include "elementwise.hpp"

namespace nvs::kernels {

GemmVariant gemm_variant_for(const DeviceProfile& p) { return p.type == DeviceType::Cpu ? GemmVariant::Texel : GemmVariant::Tiled; }

const char* gemm_variant_name(GemmVariant v) {
  switch (v) {
    case GemmVariant::Texel: return "texel";
    case GemmVariant::Tiled: return "tiled";
    default: return "auto";
  }
}

struct GemmPush {
  int32_t M, N, K, lda, ldb, ldc;
  float alpha, beta;
  int32_t a_off, b_off, c_off;
};

// The texel variant reads rows as vec4: an operand whose rows are not a multiple of 4 floats,
// or whose start is not on a 16-byte boundary, is first copied into a zero-padded matrix.
static Tensor texel_ready(Recorder& rec, const Tensor& t) {
  const int64_t rows = t.size(0), cols = t.size(1);
  if (cols % 4 == 0 && t.byte_offset() % 16 == 0) return t;
  const int64_t ld = (cols + 3) / 4 * 4;
  Tensor padded = Tensor::empty(rec.context(), {rows, ld});
  copy2d(rec, t, padded,
         {uint32_t(rows), uint32_t(ld), uint32_t(rows), uint32_t(cols), uint32_t(cols), uint32_t(ld), 0, 0, 0.0f});
  return padded;
}

void gemm(Recorder& rec, bool ta, bool tb, float alpha, const Tensor& A, const Tensor& B, float beta, const Tensor& C,
          GemmVariant variant) {
  if (!A.defined() || !B.defined() || !C.defined()) fail("gemm", "undefined tensor");
  if (A.dims() != 2 || B.dims() != 2 || C.dims() != 2)
    fail("gemm", "needs 2-D tensors, got A " + shape_string(A.shape()) + ", B " + shape_string(B.shape()) + ", C " +
                     shape_string(C.shape()));
  const int64_t M = ta ? A.size(1) : A.size(0), K = ta ? A.size(0) : A.size(1);
  const int64_t Kb = tb ? B.size(1) : B.size(0), N = tb ? B.size(0) : B.size(1);
  if (K != Kb || C.size(0) != M || C.size(1) != N)
    fail("gemm", std::string("shapes do not chain: op(A) ") + std::to_string(M) + "x" + std::to_string(K) + ", op(B) " +
                     std::to_string(Kb) + "x" + std::to_string(N) + ", C " + shape_string(C.shape()));
  if (M > INT32_MAX / 2 || N > INT32_MAX / 2 || K > INT32_MAX / 2) fail("gemm", "dimension too large");

  Context& ctx = rec.context();
  if (variant == GemmVariant::Auto) variant = gemm_variant_for(ctx.profile());
  const uint32_t ta_u = ta ? 1 : 0, tb_u = tb ? 1 : 0;
  if (variant == GemmVariant::Texel) {
    Tensor a = texel_ready(rec, A), b = texel_ready(rec, B);
    AlignedArg ga = aligned_arg(a, Access::Read, BindingKind::Texel), gb = aligned_arg(b, Access::Read, BindingKind::Texel);
    AlignedArg gc = aligned_arg(C, Access::ReadWrite);
    GemmPush push{int32_t(M), int32_t(N), int32_t(K), int32_t(a.size(1)), int32_t(b.size(1)), int32_t(N), alpha, beta,
                  int32_t(ga.offset), int32_t(gb.offset), int32_t(gc.offset)};
    // 8 lanes along N fill lavapipe's 8-wide SIMD; 4 x 8 invocations, each 32 x 16 of C.
    constexpr uint32_t WX = 8, WY = 4, TM = 32, TN = 16;
    auto& p = pipeline(ctx, "gemm_texel", "gemm_texel", {BindingKind::Texel, BindingKind::Texel, BindingKind::Storage},
                       {WX, WY, ta_u, tb_u, TM, TN / 4}, sizeof push);
    rec.dispatch(p, {ga.arg, gb.arg, gc.arg}, push, uint32_t((N + WX * TN - 1) / (WX * TN)), uint32_t((M + WY * TM - 1) / (WY * TM)));
  } else {
    AlignedArg ga = aligned_arg(A, Access::Read), gb = aligned_arg(B, Access::Read), gc = aligned_arg(C, Access::ReadWrite);
    GemmPush push{int32_t(M), int32_t(N), int32_t(K), int32_t(A.size(1)), int32_t(B.size(1)), int32_t(N), alpha, beta,
                  int32_t(ga.offset), int32_t(gb.offset), int32_t(gc.offset)};
    constexpr uint32_t WX = 16, WY = 16, BM = 64, BN = 64, BK = 16;
    auto& p = pipeline(ctx, "gemm_tiled", "gemm_tiled", {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage},
                       {WX, WY, ta_u, tb_u, BM, BN, BK}, sizeof push);
    rec.dispatch(p, {ga.arg, gb.arg, gc.arg}, push, uint32_t((N + BN - 1) / BN), uint32_t((M + BM - 1) / BM));
  }
}

}  // namespace nvs::kernels
