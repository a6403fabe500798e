#pragma once
// One PyTorch reference case (tests/reference/*.safetensors): its tensors on the host and, on
// demand, on the device, and its metadata.
#include <filesystem>
#include <string>

#include "engine/safetensors.hpp"
#include "engine/tensor.hpp"
#include "support.hpp"

namespace nvs::test {

struct ReferenceCase {
  std::string name;  // relative to tests/reference/, without ".safetensors"
  safetensors::File file;

  explicit ReferenceCase(std::string n)
      : name(std::move(n)), file(safetensors::read(std::filesystem::path(NVS_REFERENCE_DIR) / (name + ".safetensors"))) {}

  bool has(const std::string& t) const { return file.tensors.count(t) != 0; }
  const safetensors::HostTensor& host(const std::string& t) const {
    INFO(name << ": tensor " << t);
    REQUIRE(has(t));
    return file.tensors.at(t);
  }
  const std::vector<float>& values(const std::string& t) const { return host(t).data; }
  const Shape& shape(const std::string& t) const { return host(t).shape; }
  Tensor device(const std::string& t) const { return Tensor::from(context(), shape(t), values(t)); }
  const std::string& meta(const std::string& k) const {
    INFO(name << ": metadata " << k);
    REQUIRE(file.metadata.count(k));
    return file.metadata.at(k);
  }
  int meta_int(const std::string& k) const { return std::stoi(meta(k)); }
  float meta_float(const std::string& k) const { return std::stof(meta(k)); }
};

}  // namespace nvs::test
