#include "error.hpp"

#include <cstdio>

namespace nvs {

const char* vk_result_name(VkResult r) {
  switch (r) {
#define NVS_CASE(x) \
  case x:           \
    return #x;
    NVS_CASE(VK_SUCCESS)
    NVS_CASE(VK_NOT_READY)
    NVS_CASE(VK_TIMEOUT)
    NVS_CASE(VK_INCOMPLETE)
    NVS_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    NVS_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    NVS_CASE(VK_ERROR_INITIALIZATION_FAILED)
    NVS_CASE(VK_ERROR_DEVICE_LOST)
    NVS_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    NVS_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    NVS_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    NVS_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    NVS_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    NVS_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    NVS_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    NVS_CASE(VK_ERROR_FRAGMENTED_POOL)
    NVS_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
    NVS_CASE(VK_ERROR_INVALID_EXTERNAL_HANDLE)
    NVS_CASE(VK_ERROR_FRAGMENTATION)
    NVS_CASE(VK_PIPELINE_COMPILE_REQUIRED)
#undef NVS_CASE
    default:
      return "VK_ERROR_UNKNOWN";
  }
}

std::string mib(uint64_t bytes) {
  char s[32];
  std::snprintf(s, sizeof s, "%.1f MiB", double(bytes) / (1 << 20));
  return s;
}

VulkanError::VulkanError(const std::string& call, VkResult r)
    : Error(call + " failed: " + vk_result_name(r) +
            (r == VK_ERROR_DEVICE_LOST ? " (the device was lost; results of this run are gone)"
             : r == VK_ERROR_OUT_OF_DEVICE_MEMORY ? " (device memory exhausted)"
                                                  : "")),
      result(r) {}

std::string quote(std::string_view text, size_t max) {
  std::string out = "'";
  for (size_t i = 0; i < text.size() && i < max; ++i) {
    unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\x%02x", c);
      out += esc;
    } else {
      out += char(c);
    }
  }
  if (text.size() > max) out += "...";
  return out + "'";
}

}  // namespace nvs
