#include "engine/error.hpp"
#include "engine/recorder.hpp"
#include "kernels/activation.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/reference.hpp"
#include "support.hpp"

using namespace nvs;

static const int64_t kSizes[] = {1, 3, 255, 256, 257, 4099, 100000};

TEST_CASE("fill and copy", "[kernels][elementwise]") {
  Context& ctx = test::context();
  for (int64_t n : kSizes) {
    auto v = test::random_values(size_t(n), uint32_t(n));
    Tensor src = Tensor::from(ctx, {n}, v), dst = Tensor::empty(ctx, {n}), f = Tensor::empty(ctx, {n});
    Recorder rec(ctx);
    kernels::copy(rec, src, dst);
    kernels::fill(rec, f, -2.5f);
    rec.run();
    CHECK(dst.download() == v);
    CHECK(f.download() == std::vector<float>(size_t(n), -2.5f));
  }
}

TEST_CASE("copy2d pads and places blocks", "[kernels][elementwise]") {
  Context& ctx = test::context();
  // An R x C matrix into a (R + 1) x W one at column `at`, the rest of the block set to 7: by
  // elements (odd sizes) and by vec4s (every size and offset a multiple of 4).
  struct Case {
    uint32_t rows, cols, width, at;
  };
  for (const Case& k : {Case{3, 5, 8, 2}, Case{3, 8, 16, 4}}) {
    const uint32_t R = k.rows, C = k.cols, W = k.width, block = W - k.at;
    std::vector<float> v(size_t(R * C));
    for (size_t i = 0; i < v.size(); ++i) v[i] = float(i);
    Tensor src = Tensor::from(ctx, {R, C}, v), dst = Tensor::from(ctx, {R + 1, W}, std::vector<float>(size_t((R + 1) * W), -1));
    Recorder rec(ctx);
    kernels::copy2d(rec, src, dst, {R + 1, block, R, C, C, W, 0, k.at, 7.0f});
    rec.run();
    auto d = dst.download();
    for (uint32_t r = 0; r <= R; ++r)
      for (uint32_t c = 0; c < W; ++c) {
        float want = c < k.at ? -1.0f : (r < R && c - k.at < C) ? float(r * C + c - k.at) : 7.0f;
        INFO(R << "x" << C << " r " << r << " c " << c);
        CHECK(d[size_t(r * W + c)] == want);
      }
  }
  Tensor src = Tensor::empty(ctx, {3, 5}), dst = Tensor::empty(ctx, {4, 8});
  Recorder rec(ctx);
  CHECK_THROWS_WITH(kernels::copy2d(rec, src, dst, {4, 8, 3, 5, 5, 8, 0, 2, 0}), Catch::Contains("copy2d: block reaches past"));
}

TEST_CASE("add, mul, scale and axpy against the CPU", "[kernels][elementwise]") {
  Context& ctx = test::context();
  for (int64_t n : kSizes) {
    auto x = test::random_values(size_t(n), 1), y = test::random_values(size_t(n), 2);
    Tensor X = Tensor::from(ctx, {n}, x), Y = Tensor::from(ctx, {n}, y), S = Tensor::empty(ctx, {n}), P = Tensor::empty(ctx, {n});
    Tensor H = Tensor::empty(ctx, {n});
    Recorder rec(ctx);
    kernels::add(rec, X, Y, S);
    kernels::mul(rec, X, Y, P);
    kernels::scale(rec, 0.5f, X, H);
    kernels::axpy(rec, -0.75f, X, Y);
    rec.run();
    auto s = S.download(), p = P.download(), h = H.download(), a = Y.download();
    for (size_t i = 0; i < size_t(n); ++i) {
      CHECK(s[i] == x[i] + y[i]);
      CHECK(p[i] == x[i] * y[i]);
      CHECK(h[i] == 0.5f * x[i]);
      CHECK(a[i] == Approx(std::fma(-0.75f, x[i], y[i])).margin(1e-7));
    }
  }
}

TEST_CASE("sum and sum of squares against double-precision CPU sums", "[kernels][elementwise]") {
  Context& ctx = test::context();
  for (int64_t n : {int64_t(1), int64_t(63), int64_t(64), int64_t(65), int64_t(4096), int64_t(1000003)}) {
    auto x = test::random_values(size_t(n), uint32_t(n), 0, 1);
    std::vector<float> sq(x.size());
    for (size_t i = 0; i < x.size(); ++i) sq[i] = x[i] * x[i];
    Tensor X = Tensor::from(ctx, {n}, x), S = Tensor::empty(ctx, {1}), Q = Tensor::empty(ctx, {1});
    Tensor scratch = Tensor::empty(ctx, {std::max<int64_t>(1, kernels::sum_scratch_size(n))});
    Recorder rec(ctx);
    kernels::sum(rec, X, S);
    kernels::sum_of_squares(rec, X, Q, scratch);
    rec.run();
    INFO("n = " << n);
    CHECK(S.download()[0] == Approx(ref::sum(x)).epsilon(1e-6));
    CHECK(Q.download()[0] == Approx(ref::sum(sq)).epsilon(1e-6));
  }
}

TEST_CASE("element-wise ops refuse mismatched shapes before recording", "[kernels][elementwise]") {
  Context& ctx = test::context();
  Tensor a = Tensor::empty(ctx, {10}), b = Tensor::empty(ctx, {11}), one = Tensor::empty(ctx, {1});
  Recorder rec(ctx);
  CHECK_THROWS_WITH(kernels::add(rec, a, b, a), Catch::Contains("add: shapes 10 and 11 differ"));
  CHECK_THROWS_WITH(kernels::copy(rec, a, b), Catch::Contains("copy: shapes 10 and 11"));
  CHECK_THROWS_WITH(kernels::sum(rec, a, b), Catch::Contains("sum: result must hold one element"));
  CHECK_THROWS_WITH(kernels::fill(rec, Tensor(), 0), Catch::Contains("fill: undefined tensor"));
  CHECK(rec.dispatches() == 0);
}
