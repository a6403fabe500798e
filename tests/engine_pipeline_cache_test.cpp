#include <filesystem>
#include <cstring>
#include <fstream>

#include "engine/error.hpp"
#include "engine/recorder.hpp"
#include "kernels/elementwise.hpp"
#include "support.hpp"

using namespace nvs;
namespace fs = std::filesystem;

static fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("nvs-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

static void run_some_kernels(Context& ctx) {
  Tensor x = Tensor::empty(ctx, {100}), y = Tensor::empty(ctx, {100}), s = Tensor::empty(ctx, {1});
  Recorder rec(ctx);
  kernels::fill(rec, x, 1);  // a transfer, no pipeline
  kernels::add(rec, x, x, y);
  kernels::mul(rec, y, x, y);
  kernels::sum(rec, y, s);
  rec.run();
  CHECK(s.download()[0] == 200.0f);
}

static ContextOptions with_cache(const fs::path& dir) {
  ContextOptions o;
  o.cache_dir = dir;
  return o;
}

TEST_CASE("a second start finds every pipeline in the cache file", "[engine][pipeline]") {
  fs::path dir = fresh_dir("cache");
  {
    Context ctx(with_cache(dir));
    run_some_kernels(ctx);
    auto s = ctx.pipelines().stats();
    CHECK(s.misses == 3);
    CHECK(s.disk_hits == 0);
  }
  REQUIRE(fs::exists(*Context(with_cache(dir)).pipelines().file()));
  {
    Context ctx(with_cache(dir));
    run_some_kernels(ctx);
    run_some_kernels(ctx);
    auto s = ctx.pipelines().stats();
    CHECK(s.misses == 0);
    CHECK(s.disk_hits == 3);
    CHECK(s.memory_hits >= 3);
  }
  fs::remove_all(dir);
}

TEST_CASE("a corrupt or foreign cache file is ignored", "[engine][pipeline]") {
  fs::path dir = fresh_dir("corrupt");
  fs::path file;
  {
    Context ctx(with_cache(dir));
    run_some_kernels(ctx);
    file = *ctx.pipelines().file();
  }
  for (int variant = 0; variant < 3; ++variant) {
    std::vector<char> bytes;
    {
      std::ifstream in(file, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    if (variant == 0) bytes.resize(bytes.size() / 2);  // truncated
    if (variant == 1) {  // the driver header's pipelineCacheUUID altered
      uint64_t nkeys;
      std::memcpy(&nkeys, bytes.data() + 8, 8);
      bytes[8 + 8 + 8 * nkeys + 8 + 16] ^= 0x5a;
    }
    if (variant == 2) bytes.assign(100, 'x');  // not a cache at all
    std::ofstream(file, std::ios::binary | std::ios::trunc).write(bytes.data(), long(bytes.size()));
    Context ctx(with_cache(dir));
    run_some_kernels(ctx);
    CHECK(ctx.pipelines().stats().misses == 3);
  }
  fs::remove_all(dir);
}

TEST_CASE("an unwritable cache directory means no persistent cache, not a failure", "[engine][pipeline]") {
  fs::path dir = fresh_dir("unwritable");
  fs::path file = dir / "not-a-dir";
  std::ofstream(file) << "x";
  const char* old = std::getenv("XDG_CACHE_HOME");
  std::string saved = old ? old : "";
  ::setenv("XDG_CACHE_HOME", file.c_str(), 1);  // the cache would go under a regular file
  {
    Context ctx;
    CHECK(!ctx.pipelines().file().has_value());
    run_some_kernels(ctx);
  }
  if (old) ::setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  else ::unsetenv("XDG_CACHE_HOME");
  fs::remove_all(dir);
}
