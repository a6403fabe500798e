#include "pipeline.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <unistd.h>

#include "context.hpp"
#include "error.hpp"

namespace nvs {

namespace fs = std::filesystem;

// The cache file: magic, the keys of the pipelines it was made with, the driver's blob.
static constexpr char kMagic[8] = {'N', 'V', 'S', 'P', 'I', 'P', 'E', '1'};

static uint64_t fnv1a(uint64_t h, const void* data, size_t n) {
  auto p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

static constexpr uint64_t kFnvBasis = 14695981039346656037ull;

uint64_t PipelineCache::key(const PipelineDesc& d) {
  // Kernels ask for their pipeline on every dispatch: hash each embedded module once.
  auto [it, fresh] = spirv_hashes_.try_emplace(d.spirv.data(), 0);
  if (fresh) it->second = fnv1a(kFnvBasis, d.spirv.data(), d.spirv.size_bytes());
  uint64_t h = it->second;
  h = fnv1a(h, d.name.data(), d.name.size());
  h = fnv1a(h, d.bindings.data(), d.bindings.size() * sizeof(BindingKind));
  h = fnv1a(h, d.spec.data(), d.spec.size() * sizeof(uint32_t));
  return fnv1a(h, &d.push_bytes, sizeof d.push_bytes);
}

static void warn(const std::string& s) { std::fprintf(stderr, "nvs: warning: %s\n", s.c_str()); }

std::optional<fs::path> default_cache_dir() {
  fs::path dir;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) dir = fs::path(x) / "nvs";
  else if (const char* h = std::getenv("HOME"); h && *h) dir = fs::path(h) / ".cache" / "nvs";
  else {
    warn("neither XDG_CACHE_HOME nor HOME is set; running without a persistent pipeline cache");
    return std::nullopt;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir) || ::access(dir.c_str(), W_OK) != 0) {
    warn("pipeline cache directory " + dir.string() + " is not writable (" +
         (ec ? ec.message() : std::string("permission denied")) + "); running without a persistent pipeline cache");
    return std::nullopt;
  }
  return dir;
}

PipelineCache::PipelineCache(Context& ctx, std::optional<fs::path> dir) : ctx_(ctx) {
  if (dir) {
    const DeviceProfile& p = ctx.profile();
    char name[96];
    std::snprintf(name, sizeof name, "pipelines-%04x-%04x.bin", p.vendor_id, p.device_id);
    file_ = *dir / name;
  }
  load();
}

void PipelineCache::load() {
  std::vector<char> blob;
  if (file_ && fs::exists(*file_)) {
    std::ifstream in(*file_, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string why;
    size_t pos = sizeof kMagic;
    auto read_u64 = [&](uint64_t& v) {
      if (pos + 8 > bytes.size()) return false;
      std::memcpy(&v, bytes.data() + pos, 8);
      pos += 8;
      return true;
    };
    uint64_t nkeys = 0, nblob = 0;
    std::set<uint64_t> keys;
    if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) why = "not an nvs pipeline cache";
    else if (!read_u64(nkeys) || nkeys > bytes.size() / 8) why = "truncated key table";
    for (uint64_t i = 0; why.empty() && i < nkeys; ++i) {
      uint64_t k;
      if (!read_u64(k)) why = "truncated key table";
      keys.insert(k);
    }
    if (why.empty() && (!read_u64(nblob) || pos + nblob != bytes.size())) why = "truncated driver data";
    if (why.empty()) {
      // The driver's header (Vulkan spec, VkPipelineCacheHeaderVersionOne) must name this
      // device and driver build; a foreign blob is dropped rather than handed to the driver.
      const DeviceProfile& p = ctx_.profile();
      uint32_t hdr[4];
      if (nblob < 16 + VK_UUID_SIZE) why = "driver data too short";
      else {
        std::memcpy(hdr, bytes.data() + pos, 16);
        if (hdr[0] < 16 + VK_UUID_SIZE || hdr[1] != VK_PIPELINE_CACHE_HEADER_VERSION_ONE) why = "bad driver header";
        else if (hdr[2] != p.vendor_id || hdr[3] != p.device_id ||
                 std::memcmp(bytes.data() + pos + 16, p.pipeline_cache_uuid.data(), VK_UUID_SIZE) != 0)
          why = "made by another device or driver version";
      }
    }
    if (why.empty()) {
      blob.assign(bytes.begin() + long(pos), bytes.end());
      persisted_keys_ = std::move(keys);
    } else {
      warn("ignoring pipeline cache " + file_->string() + ": " + why);
    }
  }
  VkPipelineCacheCreateInfo ci{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
  ci.initialDataSize = blob.size();
  ci.pInitialData = blob.empty() ? nullptr : blob.data();
  NVS_VK(vkCreatePipelineCache(ctx_.device(), &ci, nullptr, &cache_));
}

void PipelineCache::save() {
  std::lock_guard lock(mutex_);
  if (!file_ || new_keys_.empty()) return;
  size_t n = 0;
  NVS_VK(vkGetPipelineCacheData(ctx_.device(), cache_, &n, nullptr));
  std::vector<char> blob(n);
  NVS_VK(vkGetPipelineCacheData(ctx_.device(), cache_, &n, blob.data()));
  blob.resize(n);
  std::set<uint64_t> keys = persisted_keys_;
  keys.insert(new_keys_.begin(), new_keys_.end());

  fs::path tmp = *file_;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    uint64_t nk = keys.size(), nb = blob.size();
    out.write(kMagic, sizeof kMagic);
    out.write(reinterpret_cast<const char*>(&nk), 8);
    for (uint64_t k : keys) out.write(reinterpret_cast<const char*>(&k), 8);
    out.write(reinterpret_cast<const char*>(&nb), 8);
    out.write(blob.data(), long(blob.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      warn("could not write pipeline cache " + file_->string() + "; the next start compiles again");
      return;
    }
  }
  std::error_code ec;
  fs::rename(tmp, *file_, ec);
  if (ec) warn("could not write pipeline cache " + file_->string() + ": " + ec.message());
  persisted_keys_ = std::move(keys);
  new_keys_.clear();
}

PipelineCache::~PipelineCache() {
  try {
    save();
  } catch (const std::exception& e) {
    warn(std::string("pipeline cache not saved: ") + e.what());
  }
  VkDevice dev = ctx_.device();
  for (auto& [k, p] : pipelines_) {
    vkDestroyPipeline(dev, p->pipeline, nullptr);
    vkDestroyPipelineLayout(dev, p->layout, nullptr);
    vkDestroyDescriptorSetLayout(dev, p->set_layout, nullptr);
  }
  vkDestroyPipelineCache(dev, cache_, nullptr);
}

PipelineCache::Stats PipelineCache::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

const Pipeline& PipelineCache::get(const PipelineDesc& d) {
  std::lock_guard lock(mutex_);
  const uint64_t key = this->key(d);
  if (auto it = pipelines_.find(key); it != pipelines_.end()) {
    stats_.memory_hits++;
    return *it->second;
  }
  const DeviceProfile& prof = ctx_.profile();
  if (d.push_bytes > prof.max_push_constants)
    throw Error("kernel '" + d.name + "' needs " + std::to_string(d.push_bytes) + " bytes of push constants; the device allows " +
                std::to_string(prof.max_push_constants));
  VkDevice dev = ctx_.device();
  auto p = std::make_unique<Pipeline>();
  p->name = d.name;
  p->bindings = d.bindings;
  p->push_bytes = d.push_bytes;

  std::vector<VkDescriptorSetLayoutBinding> binds;
  for (uint32_t i = 0; i < d.bindings.size(); ++i)
    binds.push_back({i,
                     is_texel(d.bindings[i]) ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                     1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
  VkDescriptorSetLayoutCreateInfo sl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  if (ctx_.push_descriptors()) sl.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  sl.bindingCount = uint32_t(binds.size());
  sl.pBindings = binds.data();
  NVS_VK(vkCreateDescriptorSetLayout(dev, &sl, nullptr, &p->set_layout));

  VkPushConstantRange pcr{VK_SHADER_STAGE_COMPUTE_BIT, 0, d.push_bytes};
  VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pl.setLayoutCount = 1;
  pl.pSetLayouts = &p->set_layout;
  pl.pushConstantRangeCount = d.push_bytes ? 1 : 0;
  pl.pPushConstantRanges = &pcr;
  NVS_VK(vkCreatePipelineLayout(dev, &pl, nullptr, &p->layout));

  VkShaderModuleCreateInfo sm{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  sm.codeSize = d.spirv.size_bytes();
  sm.pCode = d.spirv.data();
  VkShaderModule module;
  NVS_VK(vkCreateShaderModule(dev, &sm, nullptr, &module));

  std::vector<VkSpecializationMapEntry> entries;
  for (uint32_t i = 0; i < d.spec.size(); ++i) entries.push_back({i, i * 4u, 4});
  VkSpecializationInfo si{uint32_t(entries.size()), entries.data(), d.spec.size() * 4, d.spec.data()};

  VkPipelineCreationFeedback fb{};
  VkPipelineCreationFeedbackCreateInfo fbi{VK_STRUCTURE_TYPE_PIPELINE_CREATION_FEEDBACK_CREATE_INFO};
  fbi.pPipelineCreationFeedback = &fb;
  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  if (ctx_.creation_feedback()) ci.pNext = &fbi;
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_COMPUTE_BIT, module, "main",
              d.spec.empty() ? nullptr : &si};
  ci.layout = p->layout;
  VkResult r = vkCreateComputePipelines(dev, cache_, 1, &ci, nullptr, &p->pipeline);
  vkDestroyShaderModule(dev, module, nullptr);
  if (r < 0) {
    vkDestroyPipelineLayout(dev, p->layout, nullptr);
    vkDestroyDescriptorSetLayout(dev, p->set_layout, nullptr);
    throw VulkanError("vkCreateComputePipelines(" + d.name + ")", r);
  }
  if ((fb.flags & VK_PIPELINE_CREATION_FEEDBACK_VALID_BIT) &&
      (fb.flags & VK_PIPELINE_CREATION_FEEDBACK_APPLICATION_PIPELINE_CACHE_HIT_BIT))
    stats_.driver_hits++;
  if (persisted_keys_.count(key)) {
    stats_.disk_hits++;
  } else {
    stats_.misses++;
    new_keys_.insert(key);
  }
  return *(pipelines_[key] = std::move(p));
}

}  // namespace nvs
