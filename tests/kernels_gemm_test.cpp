#include "engine/error.hpp"
#include "engine/recorder.hpp"
#include "kernels/gemm.hpp"
#include "kernels/reference.hpp"
#include "support.hpp"

using namespace nvs;

struct Case {
  int M, N, K;
};
// Tile-sized, off-tile, degenerate and thin shapes (tiles: 128 x 128 texel, 64 x 64 tiled).
static const Case kCases[] = {{1, 1, 1},     {3, 5, 7},     {64, 64, 64},  {128, 128, 16}, {129, 65, 33},
                              {200, 1, 300}, {1, 300, 200}, {130, 257, 5}, {256, 128, 97}};

static void check_gemm(kernels::GemmVariant variant, bool ta, bool tb, Case c, float alpha, float beta) {
  Context& ctx = test::context();
  const auto [M, N, K] = c;
  auto a = test::random_values(size_t(M) * K, 1), b = test::random_values(size_t(K) * N, 2), cv = test::random_values(size_t(M) * N, 3);
  Tensor A = Tensor::from(ctx, ta ? Shape{K, M} : Shape{M, K}, a);
  Tensor B = Tensor::from(ctx, tb ? Shape{N, K} : Shape{K, N}, b);
  Tensor C = Tensor::from(ctx, {M, N}, cv);
  Recorder rec(ctx);
  kernels::gemm(rec, ta, tb, alpha, A, B, beta, C, variant);
  rec.run();
  ref::gemm(ta, tb, M, N, K, alpha, a, b, beta, cv);
  INFO(kernels::gemm_variant_name(variant) << (ta ? " T" : " N") << (tb ? "T " : "N ") << M << "x" << N << "x" << K);
  CHECK(test::max_scaled_error(C.download(), cv) < 2e-6 * std::sqrt(double(K)) + 1e-6);
}

TEST_CASE("GEMM in both variants and all transposes against Eigen", "[kernels][gemm]") {
  for (auto v : {kernels::GemmVariant::Texel, kernels::GemmVariant::Tiled})
    for (int t = 0; t < 4; ++t)
      for (const Case& c : kCases) check_gemm(v, t & 1, t & 2, c, 1.0f, 0.0f);
}

TEST_CASE("GEMM with alpha and beta accumulates into C", "[kernels][gemm]") {
  for (auto v : {kernels::GemmVariant::Texel, kernels::GemmVariant::Tiled}) {
    check_gemm(v, false, false, {67, 45, 23}, 0.5f, 2.0f);
    check_gemm(v, true, true, {67, 45, 23}, -1.0f, 1.0f);
  }
}

TEST_CASE("GEMM on views at any offset", "[kernels][gemm]") {
  Context& ctx = test::context();
  const int M = 9, N = 12, K = 8;
  auto a_all = test::random_values(size_t(M) * K + 8, 4), b = test::random_values(size_t(K) * N, 5);
  std::vector<float> want(size_t(M) * N);
  // Offsets of 1 element (breaks 16-byte alignment: padded), 4 (aligned) and 7.
  for (int64_t off : {1, 4, 7}) {
    Tensor a_whole = Tensor::from(ctx, {int64_t(a_all.size())}, a_all);
    Tensor A = a_whole.slice(off, off + M * K).reshape({M, K});
    Tensor c_whole = Tensor::from(ctx, {int64_t(M) * N + 8}, std::vector<float>(size_t(M) * N + 8, 5.0f));
    Tensor C = c_whole.slice(off, off + M * N).reshape({M, N});
    std::vector<float> a(a_all.begin() + off, a_all.begin() + off + M * K);
    ref::gemm(false, false, M, N, K, 1.0f, a, b, 0.0f, want);
    Tensor B = Tensor::from(ctx, {K, N}, b);
    for (auto v : {kernels::GemmVariant::Texel, kernels::GemmVariant::Tiled}) {
      Recorder rec(ctx);
      kernels::gemm(rec, false, false, 1.0f, A, B, 0.0f, C, v);
      rec.run();
      INFO(kernels::gemm_variant_name(v) << " offset " << off);
      CHECK(test::max_scaled_error(C.download(), want) < 1e-5);
      auto whole = c_whole.download();  // nothing outside the view was touched
      CHECK(whole[size_t(off - 1)] == 5.0f);
      CHECK(whole[size_t(off + M * N)] == 5.0f);
    }
  }
}

TEST_CASE("GEMM refuses shapes that do not chain, before recording", "[kernels][gemm]") {
  Context& ctx = test::context();
  Tensor A = Tensor::empty(ctx, {4, 5}), B = Tensor::empty(ctx, {6, 3}), C = Tensor::empty(ctx, {4, 3});
  Tensor v = Tensor::empty(ctx, {20});
  Recorder rec(ctx);
  CHECK_THROWS_WITH(kernels::gemm(rec, false, false, 1, A, B, 0, C), Catch::Contains("gemm: shapes do not chain: op(A) 4x5, op(B) 6x3"));
  CHECK_THROWS_WITH(kernels::gemm(rec, false, false, 1, v, B, 0, C), Catch::Contains("gemm: needs 2-D tensors"));
  CHECK(rec.dispatches() == 0);
}
