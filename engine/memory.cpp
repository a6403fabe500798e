#include "memory.hpp"

#include <algorithm>
#include <bit>
#include <string>

#include "context.hpp"
#include "error.hpp"

namespace nvs {

Allocator::Allocator(VkPhysicalDevice pd, VkDevice dev, const DeviceProfile& profile, VkDeviceSize block_size)
    : dev_(dev), block_size_(block_size), max_allocation_(profile.max_allocation_size), uma_(profile.uma) {
  vkGetPhysicalDeviceMemoryProperties(pd, &mem_);
  heap_used_.assign(mem_.memoryHeapCount, 0);
  if (max_allocation_ && block_size_ > max_allocation_) block_size_ = max_allocation_;
}

Allocator::~Allocator() {
  for (auto& b : blocks_)
    if (b) vkFreeMemory(dev_, b->memory, nullptr);
}

uint32_t Allocator::choose_type(uint32_t type_bits, MemoryKind kind) const {
  const VkMemoryPropertyFlags local = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  std::vector<VkMemoryPropertyFlags> wanted;
  if (kind == MemoryKind::Staging) wanted = {host | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, host};
  else if (uma_) wanted = {local | host | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, local | host, local};
  else wanted = {local};
  for (VkMemoryPropertyFlags w : wanted)
    for (uint32_t t = 0; t < mem_.memoryTypeCount; ++t)
      if ((type_bits & (1u << t)) && (mem_.memoryTypes[t].propertyFlags & w) == w) return t;
  throw Error("no Vulkan memory type fits a buffer of this kind");
}

bool Allocator::carve(Block& b, VkDeviceSize size, VkDeviceSize align, VkDeviceSize& offset) {
  for (auto it = b.free.begin(); it != b.free.end(); ++it) {
    VkDeviceSize start = (it->first + align - 1) / align * align;
    VkDeviceSize end = it->first + it->second;
    if (start + size > end) continue;
    VkDeviceSize head = start - it->first, tail = end - (start + size);
    VkDeviceSize first = it->first;
    b.free.erase(it);
    if (head) b.free[first] = head;
    if (tail) b.free[start + size] = tail;
    offset = start;
    return true;
  }
  return false;
}

Allocation Allocator::allocate(const VkMemoryRequirements& req, MemoryKind kind) {
  std::lock_guard lock(mutex_);
  uint32_t type = choose_type(req.memoryTypeBits, kind);
  uint32_t heap = mem_.memoryTypes[type].heapIndex;
  VkDeviceSize size = std::max<VkDeviceSize>(req.size, 1);
  if (max_allocation_ && size > max_allocation_)
    throw Error("buffer of " + mib(size) + " exceeds this device's maxMemoryAllocationSize of " + mib(max_allocation_));
  Allocation a;
  auto finish = [&](uint32_t bi, VkDeviceSize off) {
    Block& b = *blocks_[bi];
    b.live++;
    a.memory = b.memory;
    a.offset = off;
    a.size = size;
    a.block = bi;
    a.mapped = b.mapped ? static_cast<char*>(b.mapped) + off : nullptr;
    in_use_ += size;
    live_++;
    peak_ = std::max(peak_, in_use_);
    return a;
  };
  for (uint32_t bi = 0; bi < blocks_.size(); ++bi) {
    Block* b = blocks_[bi].get();
    VkDeviceSize off;
    if (b && b->type == type && carve(*b, size, req.alignment, off)) return finish(bi, off);
  }
  // A new block: the default size, or a block of its own for a buffer larger than that.
  auto b = std::make_unique<Block>();
  b->type = type;
  b->size = std::max(block_size_, size);
  const VkDeviceSize heap_size = mem_.memoryHeaps[heap].size;
  if (heap_used_[heap] + size > heap_size)
    throw OutOfDeviceMemory("out of device memory: asked for " + mib(size) + " with " + mib(heap_size - heap_used_[heap]) + " of " +
                mib(heap_size) + " available");
  if (heap_used_[heap] + b->size > heap_size) b->size = size;
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = b->size;
  ai.memoryTypeIndex = type;
  VkResult r = vkAllocateMemory(dev_, &ai, nullptr, &b->memory);
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
    throw OutOfDeviceMemory("out of device memory: vkAllocateMemory of " + mib(b->size) + " failed (" + vk_result_name(r) + ")");
  NVS_VK(r);
  heap_used_[heap] += b->size;
  if (mem_.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT)
    NVS_VK(vkMapMemory(dev_, b->memory, 0, VK_WHOLE_SIZE, 0, &b->mapped));
  b->free[0] = b->size;
  VkDeviceSize off = 0;
  carve(*b, size, req.alignment, off);
  uint32_t bi = 0;
  while (bi < blocks_.size() && blocks_[bi]) ++bi;
  if (bi == blocks_.size()) blocks_.push_back(nullptr);
  blocks_[bi] = std::move(b);
  return finish(bi, off);
}

void Allocator::free(const Allocation& a) {
  if (!a.memory) return;
  std::lock_guard lock(mutex_);
  Block& b = *blocks_[a.block];
  auto next = b.free.lower_bound(a.offset);
  VkDeviceSize off = a.offset, size = a.size;
  if (next != b.free.begin()) {
    auto prev = std::prev(next);
    if (prev->first + prev->second == off) {
      off = prev->first;
      size += prev->second;
      b.free.erase(prev);
    }
  }
  if (next != b.free.end() && off + size == next->first) {
    size += next->second;
    b.free.erase(next);
  }
  b.free[off] = size;
  b.live--;
  in_use_ -= a.size;
  live_--;
  if (b.live == 0) release_empty_blocks(b.type);
}

// Keeps one empty block per memory type for reuse and returns the others to the driver.
void Allocator::release_empty_blocks(uint32_t keep_type) {
  bool kept = false;
  for (auto& b : blocks_) {
    if (!b || b->live || b->type != keep_type) continue;
    if (!kept && b->size == block_size_) {
      kept = true;
      continue;
    }
    heap_used_[mem_.memoryTypes[b->type].heapIndex] -= b->size;
    vkFreeMemory(dev_, b->memory, nullptr);
    b.reset();
  }
}

Allocator::Stats Allocator::stats() const {
  std::lock_guard lock(mutex_);
  Stats s;
  s.in_use = in_use_;
  s.peak = peak_;
  s.allocations = live_;
  for (auto& b : blocks_)
    if (b) {
      s.blocks++;
      s.reserved += b->size;
    }
  return s;
}

uint64_t Allocator::heap_bytes(MemoryKind kind) const {
  uint32_t type = choose_type(~0u, kind);
  return mem_.memoryHeaps[mem_.memoryTypes[type].heapIndex].size;
}

// llvmpipe (lavapipe) compiles a shader variant per "texture state" of its texel-buffer
// bindings, and for a buffer that state holds whether the whole VkBuffer's size is a power of
// two. Sizes here never are: rounded up to 16 bytes (so a texel view of whole vec4s fits),
// plus spare bytes that texel views may cover (kernels/dispatch.cpp), plus 16 if the sum is
// still a power of two. One variant per shader, not one per tensor size: each takes 10-40 s.
static VkDeviceSize buffer_bytes(VkDeviceSize bytes) {
  const VkDeviceSize size = (bytes + 15) / 16 * 16 + kBufferSpareBytes;
  return std::has_single_bit(size) ? size + 16 : size;
}

Buffer::Buffer(Context& ctx, VkDeviceSize bytes, MemoryKind kind) : ctx_(ctx), size_(buffer_bytes(bytes)) {
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = size_;
  ci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
             VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT |
             VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  NVS_VK(vkCreateBuffer(ctx.device(), &ci, nullptr, &buffer_));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(ctx.device(), buffer_, &req);
  try {
    alloc_ = ctx.allocator().allocate(req, kind);
    NVS_VK(vkBindBufferMemory(ctx.device(), buffer_, alloc_.memory, alloc_.offset));
  } catch (...) {
    ctx.allocator().free(alloc_);
    vkDestroyBuffer(ctx.device(), buffer_, nullptr);
    throw;
  }
}

Buffer::~Buffer() {
  for (auto& [key, view] : views_) vkDestroyBufferView(ctx_.device(), view, nullptr);
  vkDestroyBuffer(ctx_.device(), buffer_, nullptr);
  ctx_.allocator().free(alloc_);
}

VkBufferView Buffer::texel_view(VkFormat format, VkDeviceSize offset, VkDeviceSize range) {
  std::lock_guard lock(views_mutex_);
  auto key = std::make_tuple(format, offset, range);
  auto it = views_.find(key);
  if (it != views_.end()) return it->second;
  VkBufferViewCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  ci.buffer = buffer_;
  ci.format = format;
  ci.offset = offset;
  ci.range = range;
  VkBufferView v;
  NVS_VK(vkCreateBufferView(ctx_.device(), &ci, nullptr, &v));
  views_[key] = v;
  return v;
}

}  // namespace nvs
