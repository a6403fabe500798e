#include "raster.hpp"

#include <algorithm>
#include <cstring>

#include "context.hpp"
#include "error.hpp"

namespace nvs {

static VkSampleCountFlagBits best_samples(const VkPhysicalDeviceLimits& lim, uint32_t wanted) {
  VkSampleCountFlags ok = lim.framebufferColorSampleCounts & lim.framebufferDepthSampleCounts;
  for (uint32_t s = 64; s > 1; s /= 2)
    if (s <= wanted && (ok & s)) return VkSampleCountFlagBits(s);
  return VK_SAMPLE_COUNT_1_BIT;
}

static VkFormat depth_format(VkPhysicalDevice pd) {
  for (VkFormat f : {VK_FORMAT_D32_SFLOAT, VK_FORMAT_D16_UNORM}) {
    VkFormatProperties p;
    vkGetPhysicalDeviceFormatProperties(pd, f, &p);
    if (p.optimalTilingFeatures & VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT) return f;
  }
  throw Error("this device has no depth format usable as an attachment");
}

static VkShaderModule module(VkDevice dev, std::span<const uint32_t> spirv) {
  VkShaderModuleCreateInfo ci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  ci.codeSize = spirv.size_bytes();
  ci.pCode = spirv.data();
  VkShaderModule m;
  NVS_VK(vkCreateShaderModule(dev, &ci, nullptr, &m));
  return m;
}

// A 2-D optimal-tiling image of one mip level and layer (targets and textures).
static VkImage create_image(VkDevice dev, VkFormat format, uint32_t w, uint32_t h, VkSampleCountFlagBits samples, VkImageUsageFlags usage) {
  VkImageCreateInfo ci{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ci.imageType = VK_IMAGE_TYPE_2D;
  ci.format = format;
  ci.extent = {w, h, 1};
  ci.mipLevels = ci.arrayLayers = 1;
  ci.samples = samples;
  ci.tiling = VK_IMAGE_TILING_OPTIMAL;
  ci.usage = usage;
  ci.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VkImage image;
  NVS_VK(vkCreateImage(dev, &ci, nullptr, &image));
  return image;
}

// An optimal-tiling image and a buffer must not share a bufferImageGranularity page of one
// allocation: images get whole pages of their own (the allocator serves buffers from the same
// blocks).
static VkMemoryRequirements image_requirements(VkPhysicalDevice pd, VkDevice dev, VkImage image) {
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(dev, image, &req);
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(pd, &props);
  const VkDeviceSize page = std::max<VkDeviceSize>(props.limits.bufferImageGranularity, 1);
  req.alignment = std::max(req.alignment, page);
  req.size = (req.size + page - 1) / page * page;
  return req;
}

static void image_barrier(VkCommandBuffer cb, VkImage image, VkImageLayout from, VkImageLayout to, VkAccessFlags src_access,
                          VkAccessFlags dst_access, VkPipelineStageFlags src_stage, VkPipelineStageFlags dst_stage) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cb, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

Raster::Target Raster::make_target(VkFormat format, VkSampleCountFlagBits samples, VkImageUsageFlags usage, VkImageAspectFlags aspect) {
  Target t;
  t.image = create_image(dev_, format, width_, height_, samples, usage);
  const VkMemoryRequirements req = image_requirements(ctx_.physical_device(), dev_, t.image);
  try {
    t.alloc = ctx_.allocator().allocate(req, MemoryKind::Device);
    NVS_VK(vkBindImageMemory(dev_, t.image, t.alloc.memory, t.alloc.offset));
    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = t.image;
    vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vi.format = format;
    vi.subresourceRange = {aspect, 0, 1, 0, 1};
    NVS_VK(vkCreateImageView(dev_, &vi, nullptr, &t.view));
  } catch (...) {
    destroy(t);
    throw;
  }
  return t;
}

void Raster::destroy(Target& t) {
  if (t.view) vkDestroyImageView(dev_, t.view, nullptr);
  if (t.image) vkDestroyImage(dev_, t.image, nullptr);
  if (t.alloc.memory) ctx_.allocator().free(t.alloc);
  t = Target{};
}

Raster::Raster(Context& ctx, const RasterDesc& d) : ctx_(ctx), dev_(ctx.device()), name_(d.name), width_(d.width), height_(d.height) {
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(ctx.physical_device(), &props);
  if (width_ == 0 || height_ == 0 || width_ > props.limits.maxFramebufferWidth || height_ > props.limits.maxFramebufferHeight)
    throw Error(name_ + ": a " + std::to_string(width_) + "x" + std::to_string(height_) + " target is outside this device's framebuffer limits (" +
                std::to_string(props.limits.maxFramebufferWidth) + "x" + std::to_string(props.limits.maxFramebufferHeight) + ")");
  if (d.push_bytes > props.limits.maxPushConstantsSize) throw Error(name_ + ": push constants over the device's limit");
  const VkSampleCountFlagBits samples = best_samples(props.limits, d.samples);
  samples_ = uint32_t(samples);
  depth_format_ = depth_format(ctx.physical_device());
  const bool msaa = samples_ > 1;
  try {
    color_ = make_target(VK_FORMAT_R8G8B8A8_UNORM, samples,
                         VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | (msaa ? VkImageUsageFlags(0) : VkImageUsageFlags(VK_IMAGE_USAGE_TRANSFER_SRC_BIT)), VK_IMAGE_ASPECT_COLOR_BIT);
    depth_ = make_target(depth_format_, samples, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
    if (msaa)
      resolve_ = make_target(VK_FORMAT_R8G8B8A8_UNORM, VK_SAMPLE_COUNT_1_BIT,
                             VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
    readback_ = std::make_unique<Buffer>(ctx, VkDeviceSize(width_) * height_ * 4, MemoryKind::Staging);

    // Render pass: clear colour and depth, resolve the samples (coverage becomes alpha), leave
    // the single-sample image ready for the copy to the host.
    VkAttachmentDescription att[3]{};
    att[0].format = VK_FORMAT_R8G8B8A8_UNORM;
    att[0].samples = samples;
    att[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    att[0].storeOp = msaa ? VK_ATTACHMENT_STORE_OP_DONT_CARE : VK_ATTACHMENT_STORE_OP_STORE;
    att[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    att[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    att[0].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    att[0].finalLayout = msaa ? VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL : VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    att[1] = att[0];
    att[1].format = depth_format_;
    att[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    att[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    att[2] = att[0];
    att[2].samples = VK_SAMPLE_COUNT_1_BIT;
    att[2].loadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    att[2].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    att[2].finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    VkAttachmentReference color_ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkAttachmentReference depth_ref{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
    VkAttachmentReference resolve_ref{2, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sub{};
    sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sub.colorAttachmentCount = 1;
    sub.pColorAttachments = &color_ref;
    sub.pResolveAttachments = msaa ? &resolve_ref : nullptr;
    sub.pDepthStencilAttachment = &depth_ref;
    VkSubpassDependency deps[2]{};
    // The previous frame's copy and attachment writes come before this frame's clears.
    deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
    deps[0].dstSubpass = 0;
    deps[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    deps[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT;
    deps[0].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    deps[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT;
    // The resolved (or single-sample) image is complete before the copy reads it.
    deps[1].srcSubpass = 0;
    deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
    deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    VkRenderPassCreateInfo rp{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    rp.attachmentCount = msaa ? 3 : 2;
    rp.pAttachments = att;
    rp.subpassCount = 1;
    rp.pSubpasses = &sub;
    rp.dependencyCount = 2;
    rp.pDependencies = deps;
    NVS_VK(vkCreateRenderPass(dev_, &rp, nullptr, &pass_));
    VkImageView views[3] = {color_.view, depth_.view, resolve_.view};
    VkFramebufferCreateInfo fb{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fb.renderPass = pass_;
    fb.attachmentCount = rp.attachmentCount;
    fb.pAttachments = views;
    fb.width = width_;
    fb.height = height_;
    fb.layers = 1;
    NVS_VK(vkCreateFramebuffer(dev_, &fb, nullptr, &framebuffer_));

    VkDescriptorSetLayoutBinding tex{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo sl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    sl.bindingCount = 1;
    sl.pBindings = &tex;
    NVS_VK(vkCreateDescriptorSetLayout(dev_, &sl, nullptr, &set_layout_));
    VkPushConstantRange push{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, d.push_bytes};
    VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pl.setLayoutCount = 1;
    pl.pSetLayouts = &set_layout_;
    pl.pushConstantRangeCount = d.push_bytes ? 1 : 0;
    pl.pPushConstantRanges = &push;
    NVS_VK(vkCreatePipelineLayout(dev_, &pl, nullptr, &layout_));

    VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    si.magFilter = si.minFilter = VK_FILTER_LINEAR;
    si.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
    si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    si.maxLod = 0;
    NVS_VK(vkCreateSampler(dev_, &si, nullptr, &sampler_));

    VkShaderModule vs = module(dev_, d.vertex_spirv), fs = module(dev_, d.fragment_spirv);
    VkPipelineShaderStageCreateInfo stages[2]{{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                              {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO}};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vs;
    stages[0].pName = "main";
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = fs;
    stages[1].pName = "main";
    VkVertexInputBindingDescription vb{0, d.vertex_stride, VK_VERTEX_INPUT_RATE_VERTEX};
    VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vi.vertexBindingDescriptionCount = 1;
    vi.pVertexBindingDescriptions = &vb;
    vi.vertexAttributeDescriptionCount = uint32_t(d.attributes.size());
    vi.pVertexAttributeDescriptions = d.attributes.data();
    VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    vp.viewportCount = vp.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    rs.polygonMode = VK_POLYGON_MODE_FILL;
    rs.cullMode = VK_CULL_MODE_NONE;  // meshes from files are not always consistently wound
    rs.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    rs.lineWidth = 1;
    VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    ms.rasterizationSamples = samples;
    VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    ds.depthTestEnable = ds.depthWriteEnable = VK_TRUE;
    ds.depthCompareOp = VK_COMPARE_OP_LESS;
    VkPipelineColorBlendAttachmentState blend{};
    blend.colorWriteMask = 0xF;
    VkPipelineColorBlendStateCreateInfo cbs{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    cbs.attachmentCount = 1;
    cbs.pAttachments = &blend;
    VkDynamicState dyn[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dy.dynamicStateCount = 2;
    dy.pDynamicStates = dyn;
    VkGraphicsPipelineCreateInfo gp{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    gp.stageCount = 2;
    gp.pStages = stages;
    gp.pVertexInputState = &vi;
    gp.pInputAssemblyState = &ia;
    gp.pViewportState = &vp;
    gp.pRasterizationState = &rs;
    gp.pMultisampleState = &ms;
    gp.pDepthStencilState = &ds;
    gp.pColorBlendState = &cbs;
    gp.pDynamicState = &dy;
    gp.layout = layout_;
    gp.renderPass = pass_;
    VkResult r = vkCreateGraphicsPipelines(dev_, ctx.pipelines().vk_cache(), 1, &gp, nullptr, &pipeline_);
    vkDestroyShaderModule(dev_, vs, nullptr);
    vkDestroyShaderModule(dev_, fs, nullptr);
    NVS_VK(r);

    VkCommandPoolCreateInfo cp{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    cp.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    cp.queueFamilyIndex = ctx.queue_family();
    NVS_VK(vkCreateCommandPool(dev_, &cp, nullptr, &pool_));
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = pool_;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    NVS_VK(vkAllocateCommandBuffers(dev_, &ai, &cb_));
    VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    NVS_VK(vkCreateFence(dev_, &fi, nullptr, &fence_));
  } catch (...) {
    release();
    throw;
  }
}

Raster::~Raster() { release(); }

void Raster::release() {
  if (fence_) vkDestroyFence(dev_, fence_, nullptr);
  if (pool_) vkDestroyCommandPool(dev_, pool_, nullptr);
  if (pipeline_) vkDestroyPipeline(dev_, pipeline_, nullptr);
  if (sampler_) vkDestroySampler(dev_, sampler_, nullptr);
  if (layout_) vkDestroyPipelineLayout(dev_, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(dev_, set_layout_, nullptr);
  if (framebuffer_) vkDestroyFramebuffer(dev_, framebuffer_, nullptr);
  if (pass_) vkDestroyRenderPass(dev_, pass_, nullptr);
  fence_ = VK_NULL_HANDLE, pool_ = VK_NULL_HANDLE, pipeline_ = VK_NULL_HANDLE, sampler_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE, set_layout_ = VK_NULL_HANDLE, framebuffer_ = VK_NULL_HANDLE, pass_ = VK_NULL_HANDLE;
  readback_.reset();
  destroy(resolve_);
  destroy(depth_);
  destroy(color_);
}

VkCommandBuffer Raster::one_time_begin() {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cb;
  NVS_VK(vkAllocateCommandBuffers(dev_, &ai, &cb));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  NVS_VK(vkBeginCommandBuffer(cb, &bi));
  return cb;
}

void Raster::one_time_submit(VkCommandBuffer cb) {
  VkResult r = vkEndCommandBuffer(cb);
  try {
    if (r >= 0) {
      ctx_.submit(cb, fence_);
      r = vkWaitForFences(dev_, 1, &fence_, VK_TRUE, UINT64_MAX);
      vkResetFences(dev_, 1, &fence_);
    }
  } catch (...) {
    vkFreeCommandBuffers(dev_, pool_, 1, &cb);
    throw;
  }
  vkFreeCommandBuffers(dev_, pool_, 1, &cb);
  NVS_VK(r);
}

std::shared_ptr<Buffer> Raster::upload(std::span<const uint8_t> bytes) {
  auto buf = std::make_shared<Buffer>(ctx_, bytes.size(), MemoryKind::Device);
  if (buf->mapped()) {
    std::memcpy(buf->mapped(), bytes.data(), bytes.size());
  } else {
    Buffer staging(ctx_, bytes.size(), MemoryKind::Staging);
    std::memcpy(staging.mapped(), bytes.data(), bytes.size());
    ctx_.copy_and_wait(staging, 0, *buf, 0, bytes.size());
  }
  return buf;
}

RasterTexture::~RasterTexture() {
  if (pool_) vkDestroyDescriptorPool(dev_, pool_, nullptr);
  if (view_) vkDestroyImageView(dev_, view_, nullptr);
  if (image_) vkDestroyImage(dev_, image_, nullptr);
  if (alloc_.memory) ctx_->allocator().free(alloc_);
}

std::shared_ptr<RasterTexture> Raster::texture(uint32_t w, uint32_t h, std::span<const uint8_t> rgba) {
  if (w == 0 || h == 0 || rgba.size() != size_t(w) * h * 4) throw Error(name_ + ": texture data does not match its size");
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(ctx_.physical_device(), &props);
  if (w > props.limits.maxImageDimension2D || h > props.limits.maxImageDimension2D)
    throw Error(name_ + ": a " + std::to_string(w) + "x" + std::to_string(h) + " texture is over this device's limit of " +
                std::to_string(props.limits.maxImageDimension2D) + " px a side");
  std::shared_ptr<RasterTexture> t(new RasterTexture);
  t->dev_ = dev_;
  t->ctx_ = &ctx_;
  t->image_ = create_image(dev_, VK_FORMAT_R8G8B8A8_UNORM, w, h, VK_SAMPLE_COUNT_1_BIT,
                          VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT);
  const VkMemoryRequirements req = image_requirements(ctx_.physical_device(), dev_, t->image_);
  t->alloc_ = ctx_.allocator().allocate(req, MemoryKind::Device);
  NVS_VK(vkBindImageMemory(dev_, t->image_, t->alloc_.memory, t->alloc_.offset));
  VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vi.image = t->image_;
  vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
  vi.format = VK_FORMAT_R8G8B8A8_UNORM;
  vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  NVS_VK(vkCreateImageView(dev_, &vi, nullptr, &t->view_));

  Buffer staging(ctx_, rgba.size(), MemoryKind::Staging);
  std::memcpy(staging.mapped(), rgba.data(), rgba.size());
  VkCommandBuffer cb = one_time_begin();
  image_barrier(cb, t->image_, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, VK_ACCESS_TRANSFER_WRITE_BIT,
                VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {w, h, 1};
  vkCmdCopyBufferToImage(cb, staging.handle(), t->image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
  image_barrier(cb, t->image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT,
                VK_ACCESS_SHADER_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT);
  one_time_submit(cb);

  VkDescriptorPoolSize ps{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1};
  VkDescriptorPoolCreateInfo pci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pci.maxSets = 1;
  pci.poolSizeCount = 1;
  pci.pPoolSizes = &ps;
  NVS_VK(vkCreateDescriptorPool(dev_, &pci, nullptr, &t->pool_));
  VkDescriptorSetAllocateInfo sa{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  sa.descriptorPool = t->pool_;
  sa.descriptorSetCount = 1;
  sa.pSetLayouts = &set_layout_;
  NVS_VK(vkAllocateDescriptorSets(dev_, &sa, &t->set_));
  VkDescriptorImageInfo ii{sampler_, t->view_, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet wr{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  wr.dstSet = t->set_;
  wr.descriptorCount = 1;
  wr.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  wr.pImageInfo = &ii;
  vkUpdateDescriptorSets(dev_, 1, &wr, 0, nullptr);
  return t;
}

void Raster::begin() {
  // A frame left open by an exception between begin() and end() is dropped: the buffer is
  // reset (it was never submitted).
  recording_ = false;
  NVS_VK(vkResetCommandBuffer(cb_, 0));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  NVS_VK(vkBeginCommandBuffer(cb_, &bi));
  VkClearValue clear[3]{};
  clear[1].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo rb{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rb.renderPass = pass_;
  rb.framebuffer = framebuffer_;
  rb.renderArea = {{0, 0}, {width_, height_}};
  rb.clearValueCount = samples_ > 1 ? 3 : 2;
  rb.pClearValues = clear;
  vkCmdBeginRenderPass(cb_, &rb, VK_SUBPASS_CONTENTS_INLINE);
  vkCmdBindPipeline(cb_, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_);
  recording_ = true;
  viewport(0, 0, width_, height_);
}

void Raster::viewport(uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
  if (!recording_) throw Error(name_ + ": viewport() outside begin()/end()");
  if (x + w > width_ || y + h > height_) throw Error(name_ + ": viewport outside the target");
  VkViewport v{float(x), float(y), float(w), float(h), 0.0f, 1.0f};
  VkRect2D s{{int32_t(x), int32_t(y)}, {w, h}};
  vkCmdSetViewport(cb_, 0, 1, &v);
  vkCmdSetScissor(cb_, 0, 1, &s);
}

void Raster::draw(const Buffer& vertices, const Buffer& indices, uint32_t first_index, uint32_t index_count, const RasterTexture& texture,
                  const void* push, uint32_t push_bytes) {
  if (!recording_) throw Error(name_ + ": draw() outside begin()/end()");
  if ((uint64_t(first_index) + index_count) * 4 > indices.size()) throw Error(name_ + ": draw reads past the index buffer");
  VkDeviceSize zero = 0;
  VkBuffer vb = vertices.handle();
  vkCmdBindVertexBuffers(cb_, 0, 1, &vb, &zero);
  vkCmdBindIndexBuffer(cb_, indices.handle(), 0, VK_INDEX_TYPE_UINT32);
  vkCmdBindDescriptorSets(cb_, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0, 1, &texture.set_, 0, nullptr);
  if (push_bytes) vkCmdPushConstants(cb_, layout_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, push_bytes, push);
  vkCmdDrawIndexed(cb_, index_count, 1, first_index, 0, 0);
}

std::vector<uint8_t> Raster::end() {
  if (!recording_) throw Error(name_ + ": end() without begin()");
  recording_ = false;
  vkCmdEndRenderPass(cb_);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {width_, height_, 1};
  vkCmdCopyImageToBuffer(cb_, samples_ > 1 ? resolve_.image : color_.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_->handle(), 1, &region);
  VkBufferMemoryBarrier b{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
  b.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.buffer = readback_->handle();
  b.size = VK_WHOLE_SIZE;
  vkCmdPipelineBarrier(cb_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, 1, &b, 0, nullptr);
  NVS_VK(vkEndCommandBuffer(cb_));
  ctx_.submit(cb_, fence_);
  VkResult r = vkWaitForFences(dev_, 1, &fence_, VK_TRUE, UINT64_MAX);
  vkResetFences(dev_, 1, &fence_);
  NVS_VK(r);
  const auto* p = static_cast<const uint8_t*>(readback_->mapped());
  return std::vector<uint8_t>(p, p + size_t(width_) * height_ * 4);
}

}  // namespace nvs
