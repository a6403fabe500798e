#pragma once
// One chosen Vulkan device with everything the engine keeps per device: queue, memory,
// pipelines, profiler. Create one per process (it is not cheap) and keep it alive longer than
// every buffer, tensor and recorder made from it.
#include <vulkan/vulkan.h>

#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "device_profile.hpp"
#include "instance.hpp"
#include "memory.hpp"
#include "pipeline.hpp"
#include "profiler.hpp"

namespace nvs {

struct ContextOptions {
  std::string device;  // "" -> $NVS_DEVICE, then automatic; an index or part of a device name
  Requirements requirements;
  Validation validation = validation_from_env();
  bool profile = false;  // also switched on by NVS_PROFILE=1
  bool persistent_pipeline_cache = true;
  bool push_descriptors = true;  // off: pooled descriptor sets even where push descriptors exist
  bool int64 = true;  // off: shaderInt64 left off, so kernels take the builds a device without it runs
  std::optional<std::filesystem::path> cache_dir;  // overrides $XDG_CACHE_HOME/nvs
};

class Context {
 public:
  explicit Context(ContextOptions opts = {});
  ~Context();  // prints the NVS_PROFILE table, saves the pipeline cache
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceProfile& profile() const { return profile_; }
  const Instance& instance() const { return *instance_; }
  VkPhysicalDevice physical_device() const { return physical_; }
  VkDevice device() const { return device_; }
  uint32_t queue_family() const { return queue_family_; }
  Allocator& allocator() { return *allocator_; }
  PipelineCache& pipelines() { return *pipelines_; }
  Profiler& profiler() { return profiler_; }
  bool push_descriptors() const { return push_descriptor_fn_ != nullptr; }
  PFN_vkCmdPushDescriptorSetKHR push_descriptor_fn() const { return push_descriptor_fn_; }
  bool creation_feedback() const { return creation_feedback_; }

  // Submits one command buffer to the queue, signalling `fence` (thread-safe).
  void submit(VkCommandBuffer cb, VkFence fence);
  // Copies between buffers and waits; how tensors reach non-mappable device memory.
  void copy_and_wait(const Buffer& src, VkDeviceSize src_off, const Buffer& dst, VkDeviceSize dst_off, VkDeviceSize bytes);

 private:
  std::unique_ptr<Instance> instance_;
  DeviceProfile profile_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  PFN_vkCmdPushDescriptorSetKHR push_descriptor_fn_ = nullptr;
  bool creation_feedback_ = false;
  std::mutex queue_mutex_;
  std::unique_ptr<Allocator> allocator_;
  Profiler profiler_;
  std::unique_ptr<PipelineCache> pipelines_;
  VkCommandPool transfer_pool_ = VK_NULL_HANDLE;
  std::mutex transfer_mutex_;
};

}  // namespace nvs
