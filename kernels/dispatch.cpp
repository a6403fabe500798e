#include "dispatch.hpp"

#include <algorithm>
#include <bit>

#include "engine/error.hpp"
#include "shader_registry.hpp"

namespace nvs::kernels {

const Pipeline& pipeline(Context& ctx, const std::string& shader, const std::string& name, std::vector<BindingKind> bindings,
                         std::vector<uint32_t> spec, uint32_t push_bytes) {
  return ctx.pipelines().get({name, shaders::spirv(shader), std::move(bindings), std::move(spec), push_bytes});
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
  const uint64_t align = kind == BindingKind::Texel ? prof.min_texel_offset_alignment : prof.min_storage_offset_alignment;
  BufferRange r = t.range();
  const uint64_t start = r.offset / align * align;
  // To the end of the tensor, whole 16-byte texels, never past the buffer.
  uint64_t end = std::min<uint64_t>((r.offset + r.size + 15) / 16 * 16, r.buffer->size());
  // llvmpipe JIT-compiles a new variant of a shader for each combination of "texel buffer
  // length is a power of two" over its bindings (about 30 s for the GEMM core). Views whose
  // length is never a power of two keep that to one variant; the texels added are only bounds.
  if (kind == BindingKind::Texel)
    while (std::has_single_bit((end - start) / 16) && end + 16 <= r.buffer->size()) end += 16;
  return {{{r.buffer, start, end - start}, access}, uint32_t((r.offset - start) / 4)};
}

void fail(const std::string& op, const std::string& what) { throw Error(op + ": " + what); }

}  // namespace nvs::kernels
