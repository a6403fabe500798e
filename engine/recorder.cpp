#include "recorder.hpp"

#include <algorithm>

#include "context.hpp"
#include "error.hpp"

namespace nvs {

static constexpr uint32_t kMaxTimedDispatches = 4096;

Recorder::Recorder(Context& ctx) : ctx_(ctx) {
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = ctx.queue_family();
  NVS_VK(vkCreateCommandPool(ctx.device(), &pci, nullptr, &pool_));
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  NVS_VK(vkAllocateCommandBuffers(ctx.device(), &ai, &cb_));
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  NVS_VK(vkCreateFence(ctx.device(), &fci, nullptr, &fence_));
  if (ctx.profiler().enabled() && ctx.profile().timestamps) {
    VkQueryPoolCreateInfo qci{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qci.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qci.queryCount = 2 * kMaxTimedDispatches;
    NVS_VK(vkCreateQueryPool(ctx.device(), &qci, nullptr, &queries_));
  }
}

Recorder::~Recorder() {
  try {
    if (pending_) wait();
  } catch (...) {
    // A lost device is reported by whoever waits first; here there is nobody left to tell.
  }
  VkDevice dev = ctx_.device();
  for (VkDescriptorPool p : descriptor_pools_) vkDestroyDescriptorPool(dev, p, nullptr);
  if (queries_) vkDestroyQueryPool(dev, queries_, nullptr);
  vkDestroyFence(dev, fence_, nullptr);
  vkDestroyCommandPool(dev, pool_, nullptr);
}

void Recorder::begin() {
  if (recording_) return;
  if (pending_) throw Error("recorder: record after submit() needs wait() first");
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  NVS_VK(vkBeginCommandBuffer(cb_, &bi));
  if (queries_) vkCmdResetQueryPool(cb_, queries_, 0, 2 * kMaxTimedDispatches);
  recording_ = true;
  dispatches_ = barriers_ = 0;
  timed_.clear();
}


void Recorder::order_after_earlier(std::span<const Span> reads, std::span<const Span> writes) {
  auto hit = [](const std::vector<Span>& set, const Span& s) {
    return std::any_of(set.begin(), set.end(),
                       [&](const Span& o) { return o.buffer == s.buffer && o.begin < s.end && s.begin < o.end; });
  };
  bool hazard = false;
  for (const Span& r : reads) hazard = hazard || hit(pending_writes_, r);                               // RAW
  for (const Span& w : writes) hazard = hazard || hit(pending_writes_, w) || hit(pending_reads_, w);  // WAW, WAR
  if (hazard) {
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                       VK_ACCESS_TRANSFER_WRITE_BIT;
    const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
    vkCmdPipelineBarrier(cb_, stages, stages, 0, 1, &mb, 0, nullptr, 0, nullptr);
    barriers_++;
    pending_reads_.clear();
    pending_writes_.clear();
  }
  pending_reads_.insert(pending_reads_.end(), reads.begin(), reads.end());
  pending_writes_.insert(pending_writes_.end(), writes.begin(), writes.end());
}

VkDescriptorSet Recorder::allocate_set(VkDescriptorSetLayout layout) {
  for (;; ++descriptor_pool_next_) {
    if (descriptor_pool_next_ == descriptor_pools_.size()) {
      VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2048}, {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1024}};
      VkDescriptorPoolCreateInfo ci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      ci.maxSets = 512;
      ci.poolSizeCount = 2;
      ci.pPoolSizes = sizes;
      VkDescriptorPool pool;
      NVS_VK(vkCreateDescriptorPool(ctx_.device(), &ci, nullptr, &pool));
      descriptor_pools_.push_back(pool);
    }
    VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    ai.descriptorPool = descriptor_pools_[descriptor_pool_next_];
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &layout;
    VkDescriptorSet set;
    VkResult r = vkAllocateDescriptorSets(ctx_.device(), &ai, &set);
    if (r == VK_SUCCESS) return set;
    if (r != VK_ERROR_OUT_OF_POOL_MEMORY && r != VK_ERROR_FRAGMENTED_POOL) NVS_VK(r);
  }
}

void Recorder::dispatch(const Pipeline& p, std::span<const Arg> args, const void* push, uint32_t push_bytes, uint32_t gx,
                        uint32_t gy, uint32_t gz) {
  const DeviceProfile& prof = ctx_.profile();
  auto fail = [&](const std::string& what) { throw Error("kernel '" + p.name + "': " + what); };
  if (args.size() != p.bindings.size())
    fail("got " + std::to_string(args.size()) + " buffers for " + std::to_string(p.bindings.size()) + " bindings");
  if (push_bytes != p.push_bytes)
    fail("got " + std::to_string(push_bytes) + " bytes of push constants, the pipeline takes " + std::to_string(p.push_bytes));
  const uint32_t groups[3] = {gx, gy, gz};
  for (int i = 0; i < 3; ++i)
    if (groups[i] > prof.max_workgroup_count[size_t(i)])
      fail(std::to_string(groups[i]) + " workgroups along axis " + std::to_string(i) + ", over the device's limit of " +
           std::to_string(prof.max_workgroup_count[size_t(i)]));

  std::vector<VkDescriptorBufferInfo> infos(args.size());
  std::vector<VkBufferView> views(args.size());
  std::vector<Span> reads, writes;
  for (size_t i = 0; i < args.size(); ++i) {
    const BufferRange& r = args[i].range;
    const std::string which = "binding " + std::to_string(i);
    if (!r.buffer) fail(which + " has no buffer");
    if (r.offset + r.size > r.buffer->size()) fail(which + " range lies outside its buffer");
    if (is_texel(p.bindings[i])) {
      const VkDeviceSize texel = texel_bytes(p.bindings[i]);
      if (r.offset % prof.min_texel_offset_alignment || r.size % texel)
        fail(which + ": texel views need sizes in whole texels (" + std::to_string(texel) + " bytes) and offsets aligned to " +
             std::to_string(prof.min_texel_offset_alignment));
      if (r.size / texel > prof.max_texel_buffer_elements)
        fail(which + " is " + mib(r.size) + ", over this device's maxTexelBufferElements of " +
             std::to_string(prof.max_texel_buffer_elements) + " texels");
      views[i] = r.buffer->texel_view(texel_format(p.bindings[i]), r.offset, r.size);
    } else {
      if (r.offset % prof.min_storage_offset_alignment)
        fail(which + " offset " + std::to_string(r.offset) + " is not aligned to minStorageBufferOffsetAlignment " +
             std::to_string(prof.min_storage_offset_alignment));
      if (r.size > prof.max_storage_buffer_range)
        fail(which + " is " + mib(r.size) + ", over this device's maxStorageBufferRange of " + mib(prof.max_storage_buffer_range) +
             "; split the tensor or use a smaller batch");
      infos[i] = {r.buffer->handle(), r.offset, std::max<VkDeviceSize>(r.size, 4)};
    }
    Span s{r.buffer->handle(), r.offset, r.offset + r.size};
    if (args[i].access != Access::Write) reads.push_back(s);
    if (args[i].access != Access::Read) writes.push_back(s);
  }

  begin();
  order_after_earlier(reads, writes);
  std::vector<VkWriteDescriptorSet> w(args.size());
  for (size_t i = 0; i < args.size(); ++i) {
    w[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w[i].dstBinding = uint32_t(i);
    w[i].descriptorCount = 1;
    if (is_texel(p.bindings[i])) {
      w[i].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
      w[i].pTexelBufferView = &views[i];
    } else {
      w[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      w[i].pBufferInfo = &infos[i];
    }
    keep_alive_.push_back(args[i].range.buffer);
  }
  vkCmdBindPipeline(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
  if (!w.empty()) {
    if (ctx_.push_descriptors()) {
      ctx_.push_descriptor_fn()(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, 0, uint32_t(w.size()), w.data());
    } else {
      VkDescriptorSet set = allocate_set(p.set_layout);
      for (auto& x : w) x.dstSet = set;
      vkUpdateDescriptorSets(ctx_.device(), uint32_t(w.size()), w.data(), 0, nullptr);
      vkCmdBindDescriptorSets(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, 0, 1, &set, 0, nullptr);
    }
  }
  if (push_bytes) vkCmdPushConstants(cb_, p.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
  const bool timed = queries_ && timed_.size() < kMaxTimedDispatches;
  const uint32_t q = uint32_t(2 * timed_.size());
  if (timed) vkCmdWriteTimestamp(cb_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, q);
  vkCmdDispatch(cb_, gx, gy, gz);
  if (timed) {
    vkCmdWriteTimestamp(cb_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, q + 1);
    timed_.push_back(p.name);
  }
  dispatches_++;
}

void Recorder::copy(const BufferRange& src, const BufferRange& dst) {
  if (src.size != dst.size) throw Error("copy: source is " + std::to_string(src.size) + " bytes, destination " + std::to_string(dst.size));
  if (!src.size) return;
  Span r{src.buffer->handle(), src.offset, src.offset + src.size}, w{dst.buffer->handle(), dst.offset, dst.offset + dst.size};
  begin();
  order_after_earlier({&r, 1}, {&w, 1});
  VkBufferCopy region{src.offset, dst.offset, src.size};
  vkCmdCopyBuffer(cb_, src.buffer->handle(), dst.buffer->handle(), 1, &region);
  keep_alive_.push_back(src.buffer);
  keep_alive_.push_back(dst.buffer);
}

void Recorder::fill(const BufferRange& dst, uint32_t word) {
  if (dst.offset % 4 || dst.size % 4) throw Error("fill: offset " + std::to_string(dst.offset) + " and size " + std::to_string(dst.size) + " must be multiples of 4");
  if (!dst.size) return;
  Span w{dst.buffer->handle(), dst.offset, dst.offset + dst.size};
  begin();
  order_after_earlier({}, {&w, 1});
  vkCmdFillBuffer(cb_, dst.buffer->handle(), dst.offset, dst.size, word);
  keep_alive_.push_back(dst.buffer);
}

void Recorder::submit() {
  if (!recording_) return;
  // Make every write of this recording visible to the host once the fence has signalled.
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cb_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0,
                       1, &mb, 0, nullptr, 0, nullptr);
  NVS_VK(vkEndCommandBuffer(cb_));
  recording_ = false;
  pending_reads_.clear();
  pending_writes_.clear();
  ctx_.submit(cb_, fence_);
  pending_ = true;
}

void Recorder::wait() {
  if (recording_) submit();
  if (!pending_) return;
  VkResult r = vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX);
  pending_ = false;
  NVS_VK(r);
  NVS_VK(vkResetFences(ctx_.device(), 1, &fence_));
  if (!timed_.empty()) {
    std::vector<uint64_t> ticks(2 * timed_.size());
    NVS_VK(vkGetQueryPoolResults(ctx_.device(), queries_, 0, uint32_t(ticks.size()), ticks.size() * 8, ticks.data(), 8,
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const double ns = ctx_.profile().timestamp_period;
    for (size_t i = 0; i < timed_.size(); ++i) ctx_.profiler().add(timed_[i], double(ticks[2 * i + 1] - ticks[2 * i]) * ns / 1000.0);
    timed_.clear();
  }
  NVS_VK(vkResetCommandBuffer(cb_, 0));
  for (VkDescriptorPool p : descriptor_pools_) vkResetDescriptorPool(ctx_.device(), p, 0);
  descriptor_pool_next_ = 0;
  keep_alive_.clear();
}

}  // namespace nvs
