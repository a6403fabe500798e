#pragma once
// Every failure the engine reports is an nvs::Error whose message is one line that names the
// call or the limit involved; the command line prints it and exits non-zero.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace nvs {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The device's memory (its heap, or vkAllocateMemory) could not hold an allocation: callers
// that can say what to change (a smaller batch) catch this one.
struct OutOfDeviceMemory : Error {
  using Error::Error;
};

// A Vulkan call that returned an error code; `result` lets callers tell device loss or
// memory exhaustion from other failures.
struct VulkanError : Error {
  VulkanError(const std::string& call, VkResult r);
  VkResult result;
};

const char* vk_result_name(VkResult r);
std::string mib(uint64_t bytes);  // "12.5 MiB", for messages that name sizes
// Text from a file (a name, a token, a header line), for a message: in single quotes, control
// characters as \xNN and cut after `max` bytes with "...", so that hostile input keeps the
// message on one short line and cannot drive the terminal.
std::string quote(std::string_view text, size_t max = 80);

// Throws VulkanError unless `r` is VK_SUCCESS (or another non-error status).
inline void vk_check(VkResult r, const char* call) {
  if (r < 0) throw VulkanError(call, r);
}

}  // namespace nvs

#define NVS_VK(call) ::nvs::vk_check((call), #call)
