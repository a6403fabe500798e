#pragma once
// Offscreen rasterisation: a graphics pipeline (vertex + fragment SPIR-V, one interleaved
// vertex buffer, push constants, one sampled texture) drawing into a multisampled colour and
// depth target that is resolved and read back to the host. No window, no surface. Knows
// nothing of what is drawn: the renderer of trainer/data supplies shaders and vertices.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "memory.hpp"

namespace nvs {

class Context;

struct RasterDesc {
  std::string name;  // for errors
  std::span<const uint32_t> vertex_spirv, fragment_spirv;
  uint32_t vertex_stride = 0;
  std::vector<VkVertexInputAttributeDescription> attributes;  // binding 0
  uint32_t push_bytes = 0;                                    // seen by both stages
  uint32_t width = 0, height = 0;                             // the target, in pixels
  uint32_t samples = 4;  // MSAA samples asked for; the device's best up to this is used
};

// An RGBA8 texture with a bilinear, repeating sampler, bound at set 0 binding 0.
class RasterTexture {
 public:
  ~RasterTexture();
  RasterTexture(const RasterTexture&) = delete;
  RasterTexture& operator=(const RasterTexture&) = delete;

 private:
  friend class Raster;
  RasterTexture() = default;
  VkDevice dev_ = VK_NULL_HANDLE;
  Context* ctx_ = nullptr;
  VkImage image_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  Allocation alloc_;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

class Raster {
 public:
  Raster(Context& ctx, const RasterDesc& desc);
  ~Raster();
  Raster(const Raster&) = delete;
  Raster& operator=(const Raster&) = delete;

  uint32_t samples() const { return samples_; }
  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }

  // Device buffers holding `bytes` (vertices, indices), uploaded now.
  std::shared_ptr<Buffer> upload(std::span<const uint8_t> bytes);
  // rgba: width * height * 4 bytes, top row first.
  std::shared_ptr<RasterTexture> texture(uint32_t width, uint32_t height, std::span<const uint8_t> rgba);

  // One frame (the buffers and textures drawn must live until end() returns): begin() clears
  // (dropping a frame an exception left unfinished) to transparent black; draws go to the viewport last set; end()
  // resolves, copies to the host, submits once and waits, and returns the RGBA bytes
  // (premultiplied by coverage, as a resolve averages), top row first.
  void begin();
  void viewport(uint32_t x, uint32_t y, uint32_t w, uint32_t h);
  void draw(const Buffer& vertices, const Buffer& indices, uint32_t first_index, uint32_t index_count,
            const RasterTexture& texture, const void* push, uint32_t push_bytes);
  std::vector<uint8_t> end();

 private:
  struct Target {
    VkImage image = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    Allocation alloc;
  };
  Target make_target(VkFormat format, VkSampleCountFlagBits samples, VkImageUsageFlags usage, VkImageAspectFlags aspect);
  void destroy(Target& t);
  void release();  // every Vulkan object made so far
  VkCommandBuffer one_time_begin();
  void one_time_submit(VkCommandBuffer cb);

  Context& ctx_;
  VkDevice dev_;
  std::string name_;
  uint32_t width_, height_, samples_ = 1;
  VkFormat depth_format_ = VK_FORMAT_UNDEFINED;
  Target color_, depth_, resolve_;
  std::unique_ptr<Buffer> readback_;
  VkRenderPass pass_ = VK_NULL_HANDLE;
  VkFramebuffer framebuffer_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkSampler sampler_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cb_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  bool recording_ = false;
};

}  // namespace nvs
