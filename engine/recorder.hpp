#pragma once
// Records many dispatches and copies into one command buffer. It tracks the byte ranges read
// and written since the last barrier and inserts a barrier only where the next command would
// otherwise race with an earlier one (read-after-write, write-after-read, write-after-write).
// Buffers used by a recording stay alive until its submission has finished.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "memory.hpp"
#include "pipeline.hpp"
#include "tensor.hpp"

namespace nvs {

class Context;

enum class Access { Read, Write, ReadWrite };

struct Arg {
  BufferRange range;
  Access access;
};
inline Arg in(const Tensor& t) { return {t.range(), Access::Read}; }
inline Arg out(const Tensor& t) { return {t.range(), Access::Write}; }
inline Arg inout(const Tensor& t) { return {t.range(), Access::ReadWrite}; }

class Recorder {
 public:
  explicit Recorder(Context& ctx);
  ~Recorder();  // waits for a submission still running
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  Context& context() const { return ctx_; }

  // One dispatch of `p` with `args` bound to its bindings in order. Throws nvs::Error before
  // recording anything if the arguments do not fit the pipeline or the device's limits.
  void dispatch(const Pipeline& p, std::span<const Arg> args, const void* push, uint32_t push_bytes,
                uint32_t gx, uint32_t gy = 1, uint32_t gz = 1);
  template <class Push>
  void dispatch(const Pipeline& p, std::initializer_list<Arg> args, const Push& push, uint32_t gx, uint32_t gy = 1,
                uint32_t gz = 1) {
    dispatch(p, std::span<const Arg>(args.begin(), args.size()), &push, sizeof(Push), gx, gy, gz);
  }
  void dispatch(const Pipeline& p, std::initializer_list<Arg> args, uint32_t gx, uint32_t gy = 1, uint32_t gz = 1) {
    dispatch(p, std::span<const Arg>(args.begin(), args.size()), nullptr, 0, gx, gy, gz);
  }
  void copy(const BufferRange& src, const BufferRange& dst);
  // Every 4-byte word of dst (offset and size multiples of 4) set to `word` (vkCmdFillBuffer).
  void fill(const BufferRange& dst, uint32_t word);

  void submit();  // ends the recording and submits it; returns at once
  void wait();    // waits for the submission; the recorder can then record again
  void run() {
    submit();
    wait();
  }

  uint32_t dispatches() const { return dispatches_; }  // in the current or last recording
  uint32_t barriers() const { return barriers_; }

 private:
  struct Span {
    VkBuffer buffer;
    VkDeviceSize begin, end;
  };
  void begin();
  void order_after_earlier(std::span<const Span> reads, std::span<const Span> writes);
  VkDescriptorSet allocate_set(VkDescriptorSetLayout layout);

  Context& ctx_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cb_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  std::vector<VkDescriptorPool> descriptor_pools_;
  size_t descriptor_pool_next_ = 0;
  bool recording_ = false, pending_ = false;
  std::vector<Span> pending_reads_, pending_writes_;
  std::vector<std::shared_ptr<Buffer>> keep_alive_;
  std::vector<std::string> timed_;  // kernel of each timestamp pair
  uint32_t dispatches_ = 0, barriers_ = 0;
};

}  // namespace nvs
