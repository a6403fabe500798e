#include "instance.hpp"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "error.hpp"

namespace nvs {

static std::atomic<uint64_t> g_validation_messages{0};

uint64_t validation_message_count() { return g_validation_messages.load(); }

Validation validation_from_env() {
  const char* v = std::getenv("NVS_VALIDATION");
  if (!v || !*v || std::strcmp(v, "0") == 0) return Validation::Off;
  if (std::strcmp(v, "sync") == 0) return Validation::Sync;
  return Validation::On;
}

static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                 VkDebugUtilsMessageTypeFlagsEXT,
                                                 const VkDebugUtilsMessengerCallbackDataEXT* data, void*) {
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    g_validation_messages.fetch_add(1);
    std::fprintf(stderr, "[vulkan validation] %s\n", data->pMessage);
  }
  return VK_FALSE;
}

static bool layer_available(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  for (auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

Instance::Instance(Validation v) : validation_(v) {
  static const char* kLayer = "VK_LAYER_KHRONOS_validation";
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "nvs";
  app.pEngineName = "nvs";
  app.apiVersion = VK_API_VERSION_1_2;

  std::vector<const char*> layers, exts;
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  VkValidationFeatureEnableEXT sync = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
  VkDebugUtilsMessengerCreateInfoEXT dbg{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  dbg.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  dbg.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                    VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  dbg.pfnUserCallback = on_message;

  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  if (v != Validation::Off) {
    if (!layer_available(kLayer))
      throw Error("NVS_VALIDATION is set but VK_LAYER_KHRONOS_validation is not installed (Debian: apt-get install vulkan-validationlayers)");
    layers.push_back(kLayer);
    exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    // The messenger chained here also catches messages from vkCreateInstance itself.
    ci.pNext = &dbg;
    if (v == Validation::Sync) {
      features.enabledValidationFeatureCount = 1;
      features.pEnabledValidationFeatures = &sync;
      dbg.pNext = &features;
    }
  }
  ci.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = static_cast<uint32_t>(exts.size());
  ci.ppEnabledExtensionNames = exts.data();
  VkResult r = vkCreateInstance(&ci, nullptr, &instance_);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw Error("no Vulkan driver found (vkCreateInstance: VK_ERROR_INCOMPATIBLE_DRIVER; on Debian: apt-get install mesa-vulkan-drivers)");
  NVS_VK(r);

  if (v != Validation::Off) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
    dbg.pNext = nullptr;
    if (create) NVS_VK(create(instance_, &dbg, nullptr, &messenger_));
  }

  uint32_t n = 0;
  NVS_VK(vkEnumeratePhysicalDevices(instance_, &n, nullptr));
  physical_.resize(n);
  NVS_VK(vkEnumeratePhysicalDevices(instance_, &n, physical_.data()));
  for (uint32_t i = 0; i < n; ++i) profiles_.push_back(read_device_profile(physical_[i], i));
}

Instance::~Instance() {
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
}

}  // namespace nvs
