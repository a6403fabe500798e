#include "context.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "error.hpp"

namespace nvs {

static bool env_flag(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::strcmp(v, "0") != 0;
}

static bool has_extension(VkPhysicalDevice pd, const char* name) {
  uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> exts(n);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data());
  for (auto& e : exts)
    if (std::strcmp(e.extensionName, name) == 0) return true;
  return false;
}

Context::Context(ContextOptions opts) : profiler_(opts.profile || env_flag("NVS_PROFILE")) {
  instance_ = std::make_unique<Instance>(opts.validation);
  std::string choice = opts.device;
  if (choice.empty())
    if (const char* e = std::getenv("NVS_DEVICE")) choice = e;
  uint32_t index = choose_device(instance_->profiles(), choice, opts.requirements);
  profile_ = instance_->profiles()[index];
  physical_ = instance_->physical_devices()[index];

  uint32_t qn = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &qn, nullptr);
  std::vector<VkQueueFamilyProperties> qf(qn);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &qn, qf.data());
  for (uint32_t i = 0; i < qn; ++i)
    if ((qf[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && (qf[i].queueFlags & VK_QUEUE_GRAPHICS_BIT)) {
      queue_family_ = i;
      break;
    }

  // Features: enable what the device has of what kernels may use; kernels check the profile.
  VkPhysicalDeviceVulkan12Features have12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceVulkan11Features have11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES, &have12};
  VkPhysicalDeviceFeatures2 have{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &have11};
  vkGetPhysicalDeviceFeatures2(physical_, &have);
  VkPhysicalDeviceVulkan12Features en12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  en12.shaderFloat16 = have12.shaderFloat16;
  en12.shaderInt8 = have12.shaderInt8;
  en12.storageBuffer8BitAccess = have12.storageBuffer8BitAccess;
  en12.timelineSemaphore = have12.timelineSemaphore;
  en12.hostQueryReset = have12.hostQueryReset;
  VkPhysicalDeviceVulkan11Features en11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES, &en12};
  en11.storageBuffer16BitAccess = have11.storageBuffer16BitAccess;
  VkPhysicalDeviceFeatures2 en{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &en11};
  if (!opts.int64) profile_.int64 = false;
  en.features.shaderInt64 = profile_.int64 && have.features.shaderInt64;
  en.features.robustBufferAccess = VK_FALSE;

  std::vector<const char*> exts;
  const bool push = opts.push_descriptors && profile_.push_descriptors;
  if (push) exts.push_back(VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
  // The instance asks for Vulkan 1.2, so creation feedback (core in 1.3) comes as the extension.
  creation_feedback_ = has_extension(physical_, VK_EXT_PIPELINE_CREATION_FEEDBACK_EXTENSION_NAME);
  if (creation_feedback_) exts.push_back(VK_EXT_PIPELINE_CREATION_FEEDBACK_EXTENSION_NAME);

  float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = queue_family_;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &en};
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.enabledExtensionCount = uint32_t(exts.size());
  dci.ppEnabledExtensionNames = exts.data();
  NVS_VK(vkCreateDevice(physical_, &dci, nullptr, &device_));
  vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
  if (push)
    push_descriptor_fn_ = reinterpret_cast<PFN_vkCmdPushDescriptorSetKHR>(vkGetDeviceProcAddr(device_, "vkCmdPushDescriptorSetKHR"));

  allocator_ = std::make_unique<Allocator>(physical_, device_, profile_);
  std::optional<std::filesystem::path> dir;
  if (opts.persistent_pipeline_cache) dir = opts.cache_dir ? opts.cache_dir : default_cache_dir();
  pipelines_ = std::make_unique<PipelineCache>(*this, dir);

  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = queue_family_;
  NVS_VK(vkCreateCommandPool(device_, &pci, nullptr, &transfer_pool_));
}

Context::~Context() {
  if (device_) vkDeviceWaitIdle(device_);
  if (profiler_.enabled()) {
    auto s = pipelines_->stats();
    std::fprintf(stderr, "nvs profile on %s\n", profile_.name.c_str());
    profiler_.print(stderr);
    std::fprintf(stderr,
                 "pipeline cache: %llu hits (%llu from the cache file, %llu in memory), %llu misses; driver-reported cache hits: %llu\n",
                 static_cast<unsigned long long>(s.disk_hits + s.memory_hits), static_cast<unsigned long long>(s.disk_hits),
                 static_cast<unsigned long long>(s.memory_hits), static_cast<unsigned long long>(s.misses),
                 static_cast<unsigned long long>(s.driver_hits));
  }
  if (transfer_pool_) vkDestroyCommandPool(device_, transfer_pool_, nullptr);
  pipelines_.reset();
  allocator_.reset();
  if (device_) vkDestroyDevice(device_, nullptr);
}

void Context::submit(VkCommandBuffer cb, VkFence fence) {
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb;
  std::lock_guard lock(queue_mutex_);
  NVS_VK(vkQueueSubmit(queue_, 1, &si, fence));
}

void Context::copy_and_wait(const Buffer& src, VkDeviceSize src_off, const Buffer& dst, VkDeviceSize dst_off, VkDeviceSize bytes) {
  std::lock_guard lock(transfer_mutex_);
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = transfer_pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cb;
  NVS_VK(vkAllocateCommandBuffers(device_, &ai, &cb));
  VkFence fence;
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  NVS_VK(vkCreateFence(device_, &fci, nullptr, &fence));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkBeginCommandBuffer(cb, &bi);
  VkBufferCopy region{src_off, dst_off, bytes};
  vkCmdCopyBuffer(cb, src.handle(), dst.handle(), 1, &region);
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  // Whoever reads the copy next: the host, a kernel, or the rasteriser's vertex input.
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_INDEX_READ_BIT;
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_VERTEX_INPUT_BIT, 0, 1, &mb, 0,
                       nullptr, 0, nullptr);
  NVS_VK(vkEndCommandBuffer(cb));
  VkResult r = VK_SUCCESS;
  try {
    submit(cb, fence);
    r = vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX);
  } catch (...) {
    vkDestroyFence(device_, fence, nullptr);
    vkFreeCommandBuffers(device_, transfer_pool_, 1, &cb);
    throw;
  }
  vkDestroyFence(device_, fence, nullptr);
  vkFreeCommandBuffers(device_, transfer_pool_, 1, &cb);
  NVS_VK(r);
}

}  // namespace nvs
