// The test runner: Catch2, then a failure if the Vulkan validation layer said anything at all
// while the tests ran (CTest runs every test with NVS_VALIDATION=1).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdio>
#include <memory>

#include "support.hpp"

namespace nvs::test {
static std::unique_ptr<Context> g_context;
Context& context() {
  if (!g_context) g_context = std::make_unique<Context>();
  return *g_context;
}
}  // namespace nvs::test

int main(int argc, char** argv) {
  int failed = Catch::Session().run(argc, argv);
  nvs::test::g_context.reset();
  if (uint64_t n = nvs::validation_message_count()) {
    std::fprintf(stderr, "FAILED: the Vulkan validation layer reported %llu message(s)\n", static_cast<unsigned long long>(n));
    return failed ? failed : 1;
  }
  return failed;
}
