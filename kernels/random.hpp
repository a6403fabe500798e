#pragma once
// Counter-based random numbers on the device (Philox4x32-10): element i of a fill depends
// only on (seed, stream, i), so the same seed gives the same bits on every device and in any
// dispatch order. For initialisation and augmentation.
#include <array>
#include <cstdint>
#include <vector>

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

void random_uniform(Recorder& rec, const Tensor& t, uint64_t seed, uint32_t stream, float lo, float hi);
void random_normal(Recorder& rec, const Tensor& t, uint64_t seed, uint32_t stream, float mean, float stddev);
// Kaiming-normal (PyTorch's kaiming_normal_ defaults: fan_in, gain sqrt(2)): N(0, 2 / fan_in),
// fan_in = numel / size(0) (of a conv or linear weight; size(1) x kernel for transposed).
void kaiming_normal(Recorder& rec, const Tensor& w, int64_t fan_in, uint64_t seed, uint32_t stream);

// The CPU reference of the generator (shaders/philox.glsl).
std::array<uint32_t, 4> philox4x32(std::array<uint32_t, 4> ctr, std::array<uint32_t, 2> key);
// The CPU reference of a fill (shaders/random.comp): out[i] is element i of random_uniform(seed,
// stream, a, b), or of random_normal(seed, stream, a, b) when normal.
void random_fill_reference(std::vector<float>& out, uint64_t seed, uint32_t stream, bool normal, float a, float b);

}  // namespace nvs::kernels
