// safetensors: checkpoints, a converted trunk, the reference tensors; both int64 modes.
#include "fuzz_input.hpp"
#include "engine/safetensors.hpp"

NVS_FUZZ_TARGET(safetensors) {
  auto file = nvs::fuzz::write_file("last.safetensors", data, size);
  nvs::fuzz::value_or_error([&] { nvs::safetensors::read(file); });
  nvs::fuzz::value_or_error([&] { nvs::safetensors::read(file, nvs::safetensors::Int64s::Exact); });
}
