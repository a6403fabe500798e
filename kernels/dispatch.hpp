#pragma once
// Small helpers every kernel's C++ face uses: the cached pipeline for an embedded shader, and
// 1-D work split into a 2-D grid when it exceeds maxComputeWorkGroupCount.x.
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/recorder.hpp"

namespace nvs::kernels {

// The pipeline for shaders/<shader>.comp (its STORE64 build where the device has shaderInt64);
// `name` labels it in profiles and errors.
const Pipeline& pipeline(Context& ctx, const std::string& shader, const std::string& name, std::vector<BindingKind> bindings,
                         std::vector<uint32_t> spec, uint32_t push_bytes);

struct Grid {
  uint32_t x = 1, y = 1;
};
// Workgroups for `invocations` at `local` invocations per group (the shader uses flat_index()).
Grid grid_1d(Context& ctx, uint64_t invocations, uint32_t local);
// Invocations of a workgroup that sums one channel (channel_sums.glsl: batch norm's per-channel
// plan, channel_reduce.comp): one subgroup on CPU devices, whose sum then needs no barrier
// across llvmpipe's SIMD threads (with 64 invocations, eight subgroups, batch norm over the
// small preset's channels of 1,408 elements took 2-3x as long: bench/RESULTS.md); 64 elsewhere.
uint32_t channel_local(const Context& ctx);

// A binding of `t` that starts at its buffer offset rounded down to the device's offset
// alignment for that kind of binding, for kernels that take the rest as an element offset:
// views at any offset then bind without copies.
struct AlignedArg {
  Arg arg;
  uint32_t offset;     // elements from the binding's start to the tensor's first element
  bool whole = true;   // the binding covers the whole tensor (texel_arg() may cut it)
};
AlignedArg aligned_arg(const Tensor& t, Access access, BindingKind kind = BindingKind::Storage);
// The texel view through which a kernel reads `t` (llvmpipe fetches texels for all lanes at
// once but loads storage buffers lane by lane, even as vec4s: texel reads were 2-3x faster in
// the bandwidth-bound passes): RGBA32F for a VEC4 path, bound beside the storage binding its
// scalar path reads, or R32F (TexelScalar) for reads at any index. A view longer than
// maxTexelBufferElements is cut to it and not `whole`: vec4_fits() then refuses it, and a
// kernel reading R32F texels takes its storage path.
AlignedArg texel_arg(const Tensor& t, BindingKind kind = BindingKind::Texel);
// Whether a kernel's VEC4 variant applies: `n` elements per row (or in all) and every binding's
// element offset multiples of 4, so vec4 views of the same buffers cover them exactly, and
// every binding whole; n = 0 for a kernel that masks the texels its rows share. (llvmpipe
// loads and stores storage buffers lane by lane: a vec4 per lane moves four times the data
// per access.)
bool vec4_fits(int64_t n, std::initializer_list<AlignedArg> args);
// The constants of fast_div() in shaders/common.glsl for dividing numbers below 2^31 by d >= 1.
struct FastDivisor {
  uint32_t m, l;
};
FastDivisor fast_divisor(uint32_t d);
// What fast_div() computes with them, for tests.
inline uint32_t fast_div(uint32_t a, FastDivisor f) {
  return f.l == 0 ? a : uint32_t((uint64_t(a) * f.m) >> 32) >> (f.l - 1);
}

// Throws nvs::Error "<op>: <what>" before anything is recorded.
[[noreturn]] void fail(const std::string& op, const std::string& what);

}  // namespace nvs::kernels
