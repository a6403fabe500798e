#pragma once
// Device memory: a suballocator over a few large VkDeviceMemory blocks per memory type, and
// buffers bound into it. On UMA devices (lavapipe, integrated GPUs) tensors live in mappable
// device-local memory and the host reads and writes them in place; on discrete GPUs they live
// in device-local memory and move through host-visible staging buffers.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>
#include <vector>

namespace nvs {

class Context;
struct DeviceProfile;

enum class MemoryKind {
  Device,   // where tensors live; host-mapped on UMA devices
  Staging,  // host-visible, coherent: uploads and downloads on discrete devices
};

struct Allocation {
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize offset = 0, size = 0;
  void* mapped = nullptr;  // host address of `offset`, or null
  uint32_t block = 0;
};

class Allocator {
 public:
  static constexpr VkDeviceSize kDefaultBlock = VkDeviceSize(256) << 20;

  Allocator(VkPhysicalDevice pd, VkDevice dev, const DeviceProfile& profile, VkDeviceSize block_size = kDefaultBlock);
  ~Allocator();
  Allocator(const Allocator&) = delete;
  Allocator& operator=(const Allocator&) = delete;

  // Throws nvs::Error naming the size asked for and what is available when it cannot be met.
  Allocation allocate(const VkMemoryRequirements& req, MemoryKind kind);
  void free(const Allocation& a);

  struct Stats {
    uint64_t in_use = 0, peak = 0, reserved = 0;  // bytes
    uint32_t blocks = 0;
    uint64_t allocations = 0;  // live suballocations
  };
  Stats stats() const;
  uint64_t heap_bytes(MemoryKind kind) const;  // size of the heap that kind allocates from

 private:
  struct Block {
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    uint32_t type = 0;
    void* mapped = nullptr;
    std::map<VkDeviceSize, VkDeviceSize> free;  // offset -> size, coalesced
    uint64_t live = 0;
  };
  uint32_t choose_type(uint32_t type_bits, MemoryKind kind) const;
  bool carve(Block& b, VkDeviceSize size, VkDeviceSize align, VkDeviceSize& offset);
  void release_empty_blocks(uint32_t keep_type);

  VkDevice dev_;
  VkPhysicalDeviceMemoryProperties mem_{};
  VkDeviceSize block_size_;
  VkDeviceSize max_allocation_;
  bool uma_;
  std::vector<std::unique_ptr<Block>> blocks_;  // null where a block was released
  uint64_t in_use_ = 0, peak_ = 0, live_ = 0;
  std::vector<uint64_t> heap_used_;
  mutable std::mutex mutex_;
};

// Bytes every buffer has past its data's end (rounded to 16): a texel view may reach 256 bytes
// past its tensor (kernels/dispatch.cpp).
inline constexpr uint64_t kBufferSpareBytes = 256;

// A VkBuffer bound to a suballocation. Usable as storage buffer, uniform texel buffer, vertex
// and index buffer, and transfer source and destination. Views for texel access are made on
// first use and live as long as the buffer.
class Buffer {
 public:
  Buffer(Context& ctx, VkDeviceSize bytes, MemoryKind kind);
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return alloc_.mapped; }  // null unless host-visible
  Context& context() const { return ctx_; }
  VkBufferView texel_view(VkFormat format, VkDeviceSize offset, VkDeviceSize range);

 private:
  Context& ctx_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceSize size_;
  Allocation alloc_;
  std::map<std::tuple<VkFormat, VkDeviceSize, VkDeviceSize>, VkBufferView> views_;
  std::mutex views_mutex_;
};

// A byte range of a buffer, holding the buffer alive (a recorder keeps these until its
// submission has finished).
struct BufferRange {
  std::shared_ptr<Buffer> buffer;
  VkDeviceSize offset = 0, size = 0;
};

}  // namespace nvs
