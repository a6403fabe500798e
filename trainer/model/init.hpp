#pragma once
// Initialisation of collected parameters and buffers by their own Init rule, on the device
// with the Philox generator (kernels/random.hpp). Each tensor draws from the stream named by
// a hash of its state_dict key, so a parameter's values depend only on (seed, name): the same
// for any order of collection, and unchanged when another layer is added or removed.
#include <cstdint>
#include <vector>

#include "trainer/model/layer.hpp"

namespace nvs::model {

void initialize(Recorder& rec, const std::vector<Parameter*>& tensors, uint64_t seed);
// grad = 0 for each parameter (the trainer's once-per-step reset); buffers are skipped.
void zero_grads(Recorder& rec, const std::vector<Parameter*>& params);

}  // namespace nvs::model
