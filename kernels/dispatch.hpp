#pragma once
// Small helpers every kernel's C++ face uses: the cached pipeline for an embedded shader, and
// 1-D work split into a 2-D grid when it exceeds maxComputeWorkGroupCount.x.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/context.hpp"
#include "engine/pipeline.hpp"

namespace nvs::kernels {

// The pipeline for shaders/<shader>.comp; `name` labels it in profiles and errors.
const Pipeline& pipeline(Context& ctx, const std::string& shader, const std::string& name, std::vector<BindingKind> bindings,
                         std::vector<uint32_t> spec, uint32_t push_bytes);

struct Grid {
  uint32_t x = 1, y = 1;
};
// Workgroups for `invocations` at `local` invocations per group (the shader uses flat_index()).
Grid grid_1d(Context& ctx, uint64_t invocations, uint32_t local);

uint32_t float_bits(float f);
// Throws nvs::Error "<op>: <what>" before anything is recorded.
[[noreturn]] void fail(const std::string& op, const std::string& what);

}  // namespace nvs::kernels
