#pragma once
// Host-side safetensors files (https://github.com/huggingface/safetensors): an 8-byte
// little-endian header length N, N bytes of JSON naming each tensor's dtype, shape and byte
// range, then the raw little-endian data. No Vulkan here: checkpoints and reference tensors.
//
// read() takes F32, F64, I64 and I32 tensors and gives them all as float, or I64 ones exactly
// when asked; write() writes F32 and I64 (PyTorch's int64 state, BatchNorm's
// num_batches_tracked), atomically (a temporary file in the same directory, fsync, rename).
// Every problem with a file throws nvs::Error "<path>: <problem>"; hostile files are refused
// before anything is allocated for them beyond their real size.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace nvs::safetensors {

struct HostTensor {
  std::vector<int64_t> shape;  // [] is a scalar (one element)
  std::vector<float> data;     // row-major, product(shape) values
};

// int64 values that a float would round past 2^24.
struct Int64Tensor {
  std::vector<int64_t> shape;
  std::vector<int64_t> data;
};

struct File {
  std::map<std::string, HostTensor> tensors;
  std::map<std::string, std::string> metadata;  // the header's "__metadata__"
  // Written as I64; a name may not be in both maps. read() fills it only with Int64s::Exact.
  std::map<std::string, Int64Tensor> int64_tensors;
};

// How read() gives I64 tensors: converted to float in `tensors`, or exact in `int64_tensors`.
enum class Int64s { AsFloat, Exact };

// The largest header read() accepts.
inline constexpr uint64_t max_header_bytes = 100'000'000;

File read(const std::filesystem::path& path, Int64s int64s = Int64s::AsFloat);
void write(const std::filesystem::path& path, const File& f);

}  // namespace nvs::safetensors
