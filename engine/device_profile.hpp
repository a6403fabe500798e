#pragma once
// What the engine knows about one Vulkan physical device, and how one is chosen. Pure data and
// pure functions, so device choice and feature checks are testable without a second device.
#include <vulkan/vulkan.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace nvs {

enum class DeviceType { Cpu, Discrete, Integrated, Virtual, Other };

// "cpu", "discrete", "integrated", "virtual", "other".
const char* device_type_name(DeviceType t);
std::string api_version_string(uint32_t v);

struct DeviceProfile {
  uint32_t index = 0;
  std::string name;
  DeviceType type = DeviceType::Other;
  std::string driver;  // driver name and info, e.g. "llvmpipe Mesa 22.3.6 (LLVM 15.0.6)"
  uint32_t api_version = 0;
  uint32_t vendor_id = 0, device_id = 0;
  std::array<uint8_t, VK_UUID_SIZE> pipeline_cache_uuid{};
  uint32_t subgroup_size = 1;
  uint64_t max_storage_buffer_range = 0;
  uint64_t max_texel_buffer_elements = 0;
  uint64_t max_allocation_size = 0;
  uint64_t min_storage_offset_alignment = 1;
  uint64_t min_texel_offset_alignment = 1;
  uint32_t max_shared_memory = 0;
  uint32_t max_push_constants = 0;
  std::array<uint32_t, 3> max_workgroup_count{};
  float timestamp_period = 0;  // nanoseconds per tick; 0 without timestamp support
  bool timestamps = false;
  bool fp16 = false, int8 = false, cooperative_matrix = false, push_descriptors = false;
  bool int64 = false;  // shaderInt64: the STORE64 builds of shaders (kernels/dispatch.cpp)
  bool uma = false;               // device-local memory the host can map: no staging copies
  uint64_t device_local_bytes = 0;
  bool compute_graphics_queue = false;  // a queue family with compute and graphics
  // Subgroup arithmetic (subgroupAdd ...) in compute shaders: the reductions sum within a
  // subgroup before their one barrier (a tree of barriers cost llvmpipe more than the sums).
  bool subgroup_arithmetic = false;
};

DeviceProfile read_device_profile(VkPhysicalDevice pd, uint32_t index);

// What a command needs of a device; check_requirements throws nvs::Error naming the device
// and the first missing feature.
struct Requirements {
  uint32_t min_api_version = VK_API_VERSION_1_2;
  bool fp16 = false;
  bool int8 = false;
  bool cooperative_matrix = false;
};
std::string missing_requirement(const DeviceProfile& p, const Requirements& r);  // "" if none
void check_requirements(const DeviceProfile& p, const Requirements& r);

// The device to use: `choice` is "" for automatic (discrete, then integrated, then CPU, then the
// rest, among devices meeting the requirements), a decimal index, or a case-insensitive
// substring of the device name. Throws nvs::Error listing the devices when nothing matches.
uint32_t choose_device(const std::vector<DeviceProfile>& devices, const std::string& choice,
                       const Requirements& r);

}  // namespace nvs
