#pragma once
// Compute pipelines made from embedded SPIR-V, specialization constants and a push-constant
// range; cached in memory by key and persisted across runs through a VkPipelineCache file.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

namespace nvs {

class Context;

enum class BindingKind {
  Storage,      // storage buffer (read and write)
  Texel,        // uniform texel buffer, RGBA32F: the vectorised read path on lavapipe
  TexelScalar,  // uniform texel buffer, R32F: the same for reads of one float at any index
};
inline bool is_texel(BindingKind k) { return k != BindingKind::Storage; }
inline VkFormat texel_format(BindingKind k) { return k == BindingKind::Texel ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32_SFLOAT; }
inline VkDeviceSize texel_bytes(BindingKind k) { return k == BindingKind::Texel ? 16 : 4; }

struct PipelineDesc {
  std::string name;                  // the kernel's name in profiles and errors
  std::span<const uint32_t> spirv;
  std::vector<BindingKind> bindings;  // set 0, bindings 0..n-1 in order
  std::vector<uint32_t> spec;         // specialization constants, ids 0..n-1 (floats bit-cast)
  uint32_t push_bytes = 0;
};

struct Pipeline {
  std::string name;
  std::vector<BindingKind> bindings;
  uint32_t push_bytes = 0;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
};

class PipelineCache {
 public:
  // `dir`: where the cache file lives; nullopt runs without a persistent cache.
  PipelineCache(Context& ctx, std::optional<std::filesystem::path> dir);
  ~PipelineCache();  // saves the cache file if pipelines were added
  PipelineCache(const PipelineCache&) = delete;
  PipelineCache& operator=(const PipelineCache&) = delete;

  const Pipeline& get(const PipelineDesc& desc);
  void save();  // temp file + rename; a failure is a warning

  struct Stats {
    uint64_t memory_hits = 0;  // found already made in this process
    uint64_t disk_hits = 0;    // made from an entry of the cache file
    uint64_t misses = 0;       // compiled from scratch
    uint64_t driver_hits = 0;  // creations the driver itself reported as cache hits
  };
  Stats stats() const;
  VkPipelineCache vk_cache() const { return cache_; }  // for pipelines made elsewhere (raster.cpp)
  const std::optional<std::filesystem::path>& file() const { return file_; }

 private:
  void load();
  uint64_t key(const PipelineDesc& d);
  Context& ctx_;
  std::map<const uint32_t*, uint64_t> spirv_hashes_;
  std::optional<std::filesystem::path> file_;
  VkPipelineCache cache_ = VK_NULL_HANDLE;
  std::set<uint64_t> persisted_keys_;  // keys the cache file held when loaded
  std::set<uint64_t> new_keys_;
  std::map<uint64_t, std::unique_ptr<Pipeline>> pipelines_;
  Stats stats_;
  mutable std::mutex mutex_;
};

// $XDG_CACHE_HOME/nvs, else ~/.cache/nvs; nullopt when neither can be made writable (with a
// warning on stderr).
std::optional<std::filesystem::path> default_cache_dir();

}  // namespace nvs
