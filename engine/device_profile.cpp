#include "device_profile.hpp"

#include <algorithm>
#include <cstring>

#include "error.hpp"

namespace nvs {

const char* device_type_name(DeviceType t) {
  switch (t) {
    case DeviceType::Cpu: return "cpu";
    case DeviceType::Discrete: return "discrete";
    case DeviceType::Integrated: return "integrated";
    case DeviceType::Virtual: return "virtual";
    default: return "other";
  }
}

std::string api_version_string(uint32_t v) {
  return std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v)) +
         "." + std::to_string(VK_API_VERSION_PATCH(v));
}

static DeviceType to_type(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return DeviceType::Cpu;
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return DeviceType::Discrete;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return DeviceType::Integrated;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return DeviceType::Virtual;
    default: return DeviceType::Other;
  }
}

DeviceProfile read_device_profile(VkPhysicalDevice pd, uint32_t index) {
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES, &driver};
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &subgroup};
  vkGetPhysicalDeviceProperties2(pd, &props);
  const VkPhysicalDeviceLimits& lim = props.properties.limits;

  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceFeatures2 feats{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &f12};
  vkGetPhysicalDeviceFeatures2(pd, &feats);

  uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> exts(n);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data());
  auto has_ext = [&](const char* name) {
    return std::any_of(exts.begin(), exts.end(), [&](auto& e) { return std::strcmp(e.extensionName, name) == 0; });
  };

  DeviceProfile p;
  p.index = index;
  p.name = props.properties.deviceName;
  p.type = to_type(props.properties.deviceType);
  p.driver = std::string(driver.driverName) + " " + driver.driverInfo;
  p.api_version = props.properties.apiVersion;
  p.vendor_id = props.properties.vendorID;
  p.device_id = props.properties.deviceID;
  std::memcpy(p.pipeline_cache_uuid.data(), props.properties.pipelineCacheUUID, VK_UUID_SIZE);
  p.subgroup_size = subgroup.subgroupSize;
  p.subgroup_arithmetic = (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                          (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT);
  p.max_storage_buffer_range = lim.maxStorageBufferRange;
  p.max_texel_buffer_elements = lim.maxTexelBufferElements;
  p.min_storage_offset_alignment = lim.minStorageBufferOffsetAlignment;
  p.min_texel_offset_alignment = lim.minTexelBufferOffsetAlignment;
  p.max_shared_memory = lim.maxComputeSharedMemorySize;
  p.max_push_constants = lim.maxPushConstantsSize;
  for (int i = 0; i < 3; ++i) p.max_workgroup_count[size_t(i)] = lim.maxComputeWorkGroupCount[i];
  p.fp16 = f12.shaderFloat16;
  p.int8 = f12.shaderInt8;
  p.int64 = feats.features.shaderInt64;
  p.cooperative_matrix = has_ext("VK_KHR_cooperative_matrix");
  p.push_descriptors = has_ext(VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);

  VkPhysicalDeviceMaintenance3Properties m3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
  VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &m3};
  vkGetPhysicalDeviceProperties2(pd, &props2);
  p.max_allocation_size = m3.maxMemoryAllocationSize;

  uint32_t qn = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &qn, nullptr);
  std::vector<VkQueueFamilyProperties> qf(qn);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &qn, qf.data());
  for (auto& q : qf) {
    if ((q.queueFlags & VK_QUEUE_COMPUTE_BIT) && (q.queueFlags & VK_QUEUE_GRAPHICS_BIT)) {
      p.compute_graphics_queue = true;
      p.timestamps = q.timestampValidBits > 0 && lim.timestampPeriod > 0;
      break;
    }
  }
  p.timestamp_period = p.timestamps ? lim.timestampPeriod : 0.0f;

  VkPhysicalDeviceMemoryProperties mem;
  vkGetPhysicalDeviceMemoryProperties(pd, &mem);
  for (uint32_t h = 0; h < mem.memoryHeapCount; ++h)
    if (mem.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) p.device_local_bytes += mem.memoryHeaps[h].size;
  const VkMemoryPropertyFlags uma_flags = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                          VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  bool mappable_local = false;
  for (uint32_t t = 0; t < mem.memoryTypeCount; ++t)
    if ((mem.memoryTypes[t].propertyFlags & uma_flags) == uma_flags) mappable_local = true;
  // A discrete GPU may expose a small mappable device-local window (resizable BAR); only CPU
  // and integrated devices share all their memory with the host.
  p.uma = mappable_local && (p.type == DeviceType::Cpu || p.type == DeviceType::Integrated);
  return p;
}

std::string missing_requirement(const DeviceProfile& p, const Requirements& r) {
  if (!p.compute_graphics_queue) return "a queue family with both compute and graphics";
  if (!p.subgroup_arithmetic) return "subgroup arithmetic in compute shaders";
  if (p.api_version < r.min_api_version) return "Vulkan " + api_version_string(r.min_api_version) + " (it has " + api_version_string(p.api_version) + ")";
  if (r.fp16 && !p.fp16) return "shaderFloat16";
  if (r.int8 && !p.int8) return "shaderInt8";
  if (r.cooperative_matrix && !p.cooperative_matrix) return "VK_KHR_cooperative_matrix";
  return "";
}

void check_requirements(const DeviceProfile& p, const Requirements& r) {
  std::string m = missing_requirement(p, r);
  if (!m.empty()) throw Error("device " + std::to_string(p.index) + " (" + p.name + ") lacks a needed feature: " + m);
}

static int type_rank(DeviceType t) {
  switch (t) {
    case DeviceType::Discrete: return 0;
    case DeviceType::Integrated: return 1;
    case DeviceType::Cpu: return 2;
    case DeviceType::Virtual: return 3;
    default: return 4;
  }
}

static std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

static std::string device_list(const std::vector<DeviceProfile>& devices) {
  std::string s;
  for (auto& d : devices) s += (s.empty() ? "" : ", ") + std::to_string(d.index) + ": " + d.name;
  return s.empty() ? "none" : s;
}

uint32_t choose_device(const std::vector<DeviceProfile>& devices, const std::string& choice, const Requirements& r) {
  if (devices.empty()) throw Error("no Vulkan device found (is a Vulkan driver installed? on Debian: apt-get install mesa-vulkan-drivers)");
  if (choice.empty()) {
    const DeviceProfile* best = nullptr;
    for (auto& d : devices)
      if (missing_requirement(d, r).empty() && (!best || type_rank(d.type) < type_rank(best->type))) best = &d;
    if (!best) {
      check_requirements(devices.front(), r);  // throws, naming what the first device lacks
    }
    return best->index;
  }
  const DeviceProfile* match = nullptr;
  if (choice.size() <= 9 && std::all_of(choice.begin(), choice.end(), ::isdigit)) {
    const unsigned long i = std::stoul(choice);
    for (auto& d : devices)
      if (d.index == i) match = &d;
  } else {
    for (auto& d : devices)
      if (lower(d.name).find(lower(choice)) != std::string::npos) {
        match = &d;
        break;
      }
  }
  if (!match) throw Error("no Vulkan device matches '" + choice + "' (available: " + device_list(devices) + ")");
  check_requirements(*match, r);
  return match->index;
}

}  // namespace nvs
