#pragma once
// The SPIR-V modules compiled from shaders/*.comp at build time, embedded in the binary.
#include <cstdint>
#include <span>
#include <string_view>

namespace nvs::shaders {
// The module compiled from shaders/<name>.comp; throws std::out_of_range for an unknown name.
std::span<const uint32_t> spirv(std::string_view name);
// Whether a module of that name is embedded (a STORE64 build: cmake/Shaders.cmake).
bool has(std::string_view name);
}  // namespace nvs::shaders
