#include "engine/error.hpp"
#include "engine/recorder.hpp"
#include "kernels/elementwise.hpp"
#include "support.hpp"

using namespace nvs;

TEST_CASE("a chain of 100 dependent dispatches gives the exact result", "[engine][recorder]") {
  Context& ctx = test::context();
  const int64_t n = 100003;  // several workgroups, not a multiple of any
  Tensor a = Tensor::from(ctx, {n}, std::vector<float>(n, 1.0f));
  Tensor b = Tensor::from(ctx, {n}, std::vector<float>(n, 0.0f));
  Recorder rec(ctx);
  // Fibonacci ping-pong: every step reads what the step before wrote (read-after-write) and
  // overwrites what the step before read (write-after-read).
  for (int i = 0; i < 100; ++i) {
    if (i % 2 == 0) kernels::add(rec, a, b, b);
    else kernels::add(rec, a, b, a);
  }
  rec.run();
  CHECK(rec.dispatches() == 100);
  CHECK(rec.barriers() == 99);
  // The same 100 float additions on the CPU (IEEE addition is exact to the bit on both).
  float fa = 1, fb = 0;
  for (int i = 0; i < 100; ++i) (i % 2 == 0 ? fb : fa) = fa + fb;
  auto got_a = a.download(), got_b = b.download();
  for (int64_t i = 0; i < n; i += 997) {
    CHECK(got_a[size_t(i)] == fa);
    CHECK(got_b[size_t(i)] == fb);
  }
}

TEST_CASE("barriers only where a later command depends on an earlier one", "[engine][recorder]") {
  Context& ctx = test::context();
  Tensor x = Tensor::empty(ctx, {64}), y = Tensor::empty(ctx, {64}), z = Tensor::empty(ctx, {64});
  Tensor whole = Tensor::empty(ctx, {128});
  Recorder rec(ctx);
  kernels::fill(rec, x, 1);
  kernels::fill(rec, y, 2);
  kernels::fill(rec, whole.slice(0, 64), 3);
  kernels::fill(rec, whole.slice(64, 128), 4);  // disjoint range of the same buffer
  CHECK(rec.barriers() == 0);
  kernels::add(rec, x, y, z);  // reads x, y: read-after-write
  CHECK(rec.barriers() == 1);
  kernels::mul(rec, x, y, whole.slice(0, 64));  // reads only: no new hazard on x, y; writes whole[0:64]
  CHECK(rec.barriers() == 1);
  kernels::fill(rec, x, 5);  // write-after-read of x
  CHECK(rec.barriers() == 2);
  kernels::fill(rec, x, 6);  // write-after-write
  CHECK(rec.barriers() == 3);
  rec.run();
  CHECK(x.download() == std::vector<float>(64, 6.0f));
  CHECK(z.download() == std::vector<float>(64, 3.0f));
  auto w = whole.download();
  CHECK(w[0] == 2.0f);
  CHECK(w[127] == 4.0f);
}

TEST_CASE("copies are ordered with dispatches", "[engine][recorder]") {
  Context& ctx = test::context();
  Tensor x = Tensor::empty(ctx, {1000}), y = Tensor::empty(ctx, {1000});
  Recorder rec(ctx);
  kernels::fill(rec, x, 3);
  rec.copy(x.range(), y.range());
  kernels::axpy(rec, 2.0f, y, x);  // x = 3 + 2 * 3
  rec.run();
  CHECK(x.download() == std::vector<float>(1000, 9.0f));
  CHECK_THROWS_WITH(rec.copy(x.range(), y.slice(0, 10).range()), Catch::Contains("copy: source is 4000 bytes"));
}

TEST_CASE("a recorder is reusable and keeps temporaries alive until its work is done", "[engine][recorder]") {
  Context& ctx = test::context();
  Recorder rec(ctx);
  Tensor out = Tensor::empty(ctx, {1});
  for (int round = 1; round <= 3; ++round) {
    {
      Tensor tmp = Tensor::from(ctx, {777}, std::vector<float>(777, float(round)));
      kernels::sum(rec, tmp, out);  // tmp and the sum's partials die here, before the run
    }
    rec.run();
    CHECK(out.download()[0] == float(777 * round));
  }
}

TEST_CASE("pooled descriptor sets work where push descriptors are not used", "[engine][recorder]") {
  ContextOptions o;
  o.push_descriptors = false;
  Context ctx(o);
  REQUIRE(!ctx.push_descriptors());
  Tensor x = Tensor::from(ctx, {300}, std::vector<float>(300, 1.0f)), s = Tensor::empty(ctx, {1});
  Recorder rec(ctx);
  for (int round = 0; round < 2; ++round) {  // more sets than one pool holds, then a reset
    for (int i = 0; i < 700; ++i) kernels::axpy(rec, 1.0f, x, x);
    kernels::fill(rec, x, 1.0f);
    kernels::sum(rec, x, s);
    rec.run();
    CHECK(s.download()[0] == 300.0f);
  }
}
