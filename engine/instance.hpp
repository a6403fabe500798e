#pragma once
// The Vulkan instance: loader, optional Khronos validation with a debug messenger, and the
// list of physical devices with their profiles.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

#include "device_profile.hpp"

namespace nvs {

enum class Validation { Off, On, Sync };  // Sync adds synchronization validation

// From NVS_VALIDATION: unset or "0" -> Off, "sync" -> Sync, anything else -> On.
Validation validation_from_env();

// Warnings and errors the validation layer reported in this process so far (tests fail on any).
uint64_t validation_message_count();

class Instance {
 public:
  explicit Instance(Validation v = validation_from_env());
  ~Instance();
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  VkInstance handle() const { return instance_; }
  const std::vector<VkPhysicalDevice>& physical_devices() const { return physical_; }
  const std::vector<DeviceProfile>& profiles() const { return profiles_; }
  Validation validation() const { return validation_; }

 private:
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  Validation validation_;
  std::vector<VkPhysicalDevice> physical_;
  std::vector<DeviceProfile> profiles_;
};

}  // namespace nvs
