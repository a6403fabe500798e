#include "engine/device_profile.hpp"
#include "engine/error.hpp"
#include "support.hpp"

using namespace nvs;

static DeviceProfile fake(uint32_t index, const char* name, DeviceType type) {
  DeviceProfile p;
  p.index = index;
  p.name = name;
  p.type = type;
  p.api_version = VK_API_VERSION_1_3;
  p.compute_graphics_queue = true;
  p.subgroup_arithmetic = true;
  return p;
}

TEST_CASE("the lavapipe device is listed with its limits", "[engine][device]") {
  Instance instance;
  REQUIRE(!instance.profiles().empty());
  bool found = false;
  for (auto& p : instance.profiles()) {
    if (p.type != DeviceType::Cpu) continue;
    found = true;
    CHECK(p.max_storage_buffer_range >= (64u << 20));
    CHECK(p.subgroup_size >= 1);
    CHECK(p.max_texel_buffer_elements > 0);
    CHECK(p.compute_graphics_queue);
    CHECK(p.subgroup_arithmetic);
    CHECK(!p.driver.empty());
  }
  CHECK(found);
  CHECK(test::context().profile().name == instance.profiles()[choose_device(instance.profiles(), "", {})].name);
}

TEST_CASE("device choice prefers discrete, then integrated, then CPU", "[engine][device]") {
  std::vector<DeviceProfile> d = {fake(0, "llvmpipe", DeviceType::Cpu), fake(1, "Intel UHD", DeviceType::Integrated),
                                  fake(2, "NVIDIA H100", DeviceType::Discrete)};
  CHECK(choose_device(d, "", {}) == 2);
  d[2].api_version = VK_API_VERSION_1_1;  // too old: skipped by the automatic choice
  CHECK(choose_device(d, "", {}) == 1);
  CHECK(choose_device({d[0]}, "", {}) == 0);
  CHECK(choose_device(d, "0", {}) == 0);
  CHECK(choose_device(d, "intel", {}) == 1);
  CHECK(choose_device(d, "LLVMPIPE", {}) == 0);
}

TEST_CASE("an unknown device or a missing feature is one clear error", "[engine][device]") {
  std::vector<DeviceProfile> d = {fake(0, "llvmpipe", DeviceType::Cpu)};
  CHECK_THROWS_WITH(choose_device(d, "7", {}), Catch::Contains("no Vulkan device matches '7'") && Catch::Contains("0: llvmpipe"));
  CHECK_THROWS_WITH(choose_device(d, "radeon", {}), Catch::Contains("no Vulkan device matches 'radeon'"));
  CHECK_THROWS_WITH(choose_device(d, "99999999999999999999", {}), Catch::Contains("no Vulkan device matches"));
  CHECK_THROWS_WITH(choose_device({}, "", {}), Catch::Contains("no Vulkan device found"));
  Requirements coop;
  coop.cooperative_matrix = true;
  CHECK_THROWS_WITH(choose_device(d, "0", coop), Catch::Contains("lacks a needed feature: VK_KHR_cooperative_matrix"));
  CHECK_THROWS_WITH(choose_device(d, "", coop), Catch::Contains("llvmpipe") && Catch::Contains("cooperative_matrix"));
  d[0].subgroup_arithmetic = false;
  CHECK_THROWS_WITH(check_requirements(d[0], {}), Catch::Contains("lacks a needed feature: subgroup arithmetic in compute shaders"));
  d[0].subgroup_arithmetic = true;
  d[0].api_version = VK_API_VERSION_1_1;
  CHECK_THROWS_WITH(check_requirements(d[0], {}), Catch::Contains("Vulkan 1.2.0 (it has 1.1.0)"));
}
