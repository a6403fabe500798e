#include "engine/error.hpp"
#include "engine/recorder.hpp"
#include "engine/tensor.hpp"
#include "kernels/elementwise.hpp"
#include "support.hpp"

using namespace nvs;

TEST_CASE("upload and download round-trip exactly", "[engine][tensor]") {
  auto v = test::random_values(12345, 1);
  Tensor t = Tensor::from(test::context(), {5, 3, 823}, v);
  CHECK(t.numel() == 12345);
  CHECK(t.bytes() == 12345 * 4);
  CHECK(t.download() == v);
}

TEST_CASE("slices and reshapes are views of the same storage", "[engine][tensor]") {
  Context& ctx = test::context();
  std::vector<float> v(4 * 6);
  for (size_t i = 0; i < v.size(); ++i) v[i] = float(i);
  Tensor t = Tensor::from(ctx, {4, 2, 3}, v);
  Tensor s = t.slice(1, 3);
  CHECK(s.shape() == Shape{2, 2, 3});
  CHECK(s.buffer() == t.buffer());
  CHECK(s.download() == std::vector<float>(v.begin() + 6, v.begin() + 18));
  Tensor r = t.reshape({-1, 6});
  CHECK(r.shape() == Shape{4, 6});
  CHECK(r.buffer() == t.buffer());
  // Writing through a view changes the parent.
  s.slice(0, 1).upload(std::vector<float>(6, -1.0f));
  auto back = t.download();
  CHECK(back[5] == 5.0f);
  CHECK(back[6] == -1.0f);
  CHECK(back[11] == -1.0f);
  CHECK(back[12] == 12.0f);
  // A kernel writing into a slice leaves the rest alone.
  Recorder rec(ctx);
  kernels::fill(rec, t.slice(3, 4), 9.0f);
  rec.run();
  back = t.download();
  CHECK(back[17] == 17.0f);
  CHECK(back[18] == 9.0f);
  CHECK(back[23] == 9.0f);
}

TEST_CASE("bad shapes, slices and reshapes are refused", "[engine][tensor]") {
  Context& ctx = test::context();
  CHECK_THROWS_WITH(Tensor::empty(ctx, {2, 0}), Catch::Contains("2x0") && Catch::Contains("not positive"));
  CHECK_THROWS_WITH(Tensor::empty(ctx, {1, 2, 3, 4, 5, 6}), Catch::Contains("1 to 5 dimensions"));
  Tensor t = Tensor::empty(ctx, {4, 6});
  CHECK_THROWS_WITH(t.slice(3, 5), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(t.reshape({5, 5}), Catch::Contains("cannot reshape 4x6"));
  CHECK_THROWS_WITH(t.reshape({-1, -1}), Catch::Contains("at most one"));
  CHECK_THROWS_WITH(t.upload(std::vector<float>(3)), Catch::Contains("upload of 3 values"));
}

TEST_CASE("a tensor over maxStorageBufferRange is refused by name before dispatch", "[engine][tensor]") {
  Context& ctx = test::context();
  const uint64_t limit = ctx.profile().max_storage_buffer_range;
  if (limit >= ctx.profile().max_allocation_size) { WARN("this device has no storage-range limit below its allocation limit"); return; }
  Tensor big = Tensor::empty(ctx, {int64_t(limit / 4 + 1024)});
  Recorder rec(ctx);
  CHECK_THROWS_WITH(kernels::add(rec, big, big, big), Catch::Contains("maxStorageBufferRange") && Catch::Contains("kernel 'add"));
  CHECK(rec.dispatches() == 0);
}
