#include <cstring>

#include "engine/error.hpp"
#include "engine/memory.hpp"
#include "engine/tensor.hpp"
#include "support.hpp"

using namespace nvs;

TEST_CASE("the allocator suballocates few blocks and reuses freed ranges", "[engine][memory]") {
  Context& ctx = test::context();
  const auto before = ctx.allocator().stats();
  std::vector<std::unique_ptr<Buffer>> bufs;
  std::mt19937 rng(3);
  for (int i = 0; i < 300; ++i) bufs.push_back(std::make_unique<Buffer>(ctx, 4 + rng() % (1 << 16), MemoryKind::Device));
  auto s = ctx.allocator().stats();
  CHECK(s.allocations == before.allocations + 300);
  CHECK(s.blocks <= before.blocks + 1);  // 300 buffers, at most one new block
  // Buffers do not overlap: write a distinct pattern into each, read all back.
  if (ctx.profile().uma) {
    for (size_t i = 0; i < bufs.size(); ++i) std::memset(bufs[i]->mapped(), int(i & 0xff), bufs[i]->size());
    for (size_t i = 0; i < bufs.size(); ++i) {
      auto* p = static_cast<unsigned char*>(bufs[i]->mapped());
      CHECK((p[0] == (i & 0xff) && p[bufs[i]->size() - 1] == (i & 0xff)));
    }
  }
  for (size_t i = 0; i < bufs.size(); i += 2) bufs[i].reset();  // free every other one
  const auto half = ctx.allocator().stats();
  CHECK(half.allocations == before.allocations + 150);
  for (int i = 0; i < 150; ++i) bufs.push_back(std::make_unique<Buffer>(ctx, 4 + rng() % (1 << 15), MemoryKind::Device));
  CHECK(ctx.allocator().stats().reserved == half.reserved);  // fitted into the freed holes
  bufs.clear();
  auto after = ctx.allocator().stats();
  CHECK(after.in_use == before.in_use);
  CHECK(after.allocations == before.allocations);
}

TEST_CASE("allocations past the device's limits fail with the sizes named", "[engine][memory]") {
  Context& ctx = test::context();
  const uint64_t too_big = ctx.profile().max_allocation_size + (1u << 20);
  CHECK_THROWS_WITH(Buffer(ctx, too_big, MemoryKind::Device), Catch::Contains("exceeds this device's maxMemoryAllocationSize"));
  // Filling the heap with the largest allowed buffers ends in a clear out-of-memory error,
  // and everything is usable again once they are released.
  std::vector<std::unique_ptr<Buffer>> held;
  const uint64_t chunk = std::min<uint64_t>(ctx.profile().max_allocation_size, 512ull << 20);
  const uint64_t heap = ctx.allocator().heap_bytes(MemoryKind::Device);
  if (heap <= (8ull << 30)) {
    std::string message;
    try {
      for (uint64_t i = 0; i <= heap / chunk + 1; ++i) held.push_back(std::make_unique<Buffer>(ctx, chunk, MemoryKind::Device));
    } catch (const Error& e) {
      message = e.what();
    }
    CHECK_THAT(message, Catch::Contains("out of device memory") && Catch::Contains("asked for"));
    held.clear();
  }
  CHECK_NOTHROW(Buffer(ctx, 1 << 20, MemoryKind::Device));
}

TEST_CASE("staging memory is host-visible", "[engine][memory]") {
  Buffer b(test::context(), 1000, MemoryKind::Staging);
  REQUIRE(b.mapped() != nullptr);
  std::memset(b.mapped(), 7, 1000);
}
