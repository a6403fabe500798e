#include "dispatch.hpp"

#include <algorithm>
#include <bit>

#include "engine/error.hpp"
#include "shader_registry.hpp"

namespace nvs::kernels {

const Pipeline& pipeline(Context& ctx, const std::string& shader, const std::string& name, std::vector<BindingKind> bindings,
                         std::vector<uint32_t> spec, uint32_t push_bytes) {
  // A shader's STORE64 build where there is one and the device has shaderInt64 (shaders/store64.glsl).
  const std::string wide = shader + "_store64";
  const bool store64 = ctx.profile().int64 && shaders::has(wide);
  return ctx.pipelines().get({name, shaders::spirv(store64 ? wide : shader), std::move(bindings), std::move(spec), push_bytes});
}

uint32_t channel_local(const Context& ctx) {
  return ctx.profile().type == DeviceType::Cpu ? std::max(ctx.profile().subgroup_size, 1u) : 64u;
}

Grid grid_1d(Context& ctx, uint64_t invocations, uint32_t local) {
  uint64_t groups = (invocations + local - 1) / local;
  const uint64_t max_x = ctx.profile().max_workgroup_count[0];
  if (groups <= max_x) return {uint32_t(std::max<uint64_t>(groups, 1)), 1};
  uint64_t y = (groups + max_x - 1) / max_x;
  return {uint32_t(max_x), uint32_t(y)};
}

AlignedArg aligned_arg(const Tensor& t, Access access, BindingKind kind) {
  const DeviceProfile& prof = t.context().profile();
  const uint64_t align = is_texel(kind) ? prof.min_texel_offset_alignment : prof.min_storage_offset_alignment;
  BufferRange r = t.range();
  const uint64_t start = r.offset / align * align;
  // To the end of the tensor, whole 16-byte texels, never past the buffer.
  uint64_t end = std::min<uint64_t>((r.offset + r.size + 15) / 16 * 16, r.buffer->size());
  // llvmpipe keys its shader variants on each texel view's "last mip level", which for a
  // buffer view aliases bits 8-15 of the view's size in bytes (Mesa's pipe_sampler_view
  // union): keep that byte non-zero, so every view size gives the same variant. The texels
  // added are only bounds; every buffer has kBufferSpareBytes past its data (memory.hpp).
  if (is_texel(kind) && ((end - start) >> 8 & 0xff) == 0) end += 256;
  return {{{r.buffer, start, end - start}, access}, uint32_t((r.offset - start) / 4)};
}

AlignedArg texel_arg(const Tensor& t, BindingKind kind) {
  AlignedArg a = aligned_arg(t, Access::Read, kind);
  const uint64_t limit = t.context().profile().max_texel_buffer_elements * texel_bytes(kind);
  if (a.arg.range.size > limit) a.arg.range.size = limit, a.whole = false;
  return a;
}

bool vec4_fits(int64_t n, std::initializer_list<AlignedArg> args) {
  if (n % 4 != 0) return false;
  for (const AlignedArg& a : args)
    if (a.offset % 4 != 0 || !a.whole) return false;
  return true;
}

FastDivisor fast_divisor(uint32_t d) {
  if (d == 0 || d > (1u << 31)) throw Error("fast_divisor: divisor " + std::to_string(d) + " out of range");
  if (d == 1) return {0, 0};
  const uint32_t l = uint32_t(std::bit_width(d - 1));  // ceil(log2 d)
  const uint64_t m = ((uint64_t(1) << (31 + l)) + d - 1) / d;  // < 2^32 (see common.glsl)
  return {uint32_t(m), l};
}

void fail(const std::string& op, const std::string& what) { throw Error(op + ": " + what); }

}  // namespace nvs::kernels
