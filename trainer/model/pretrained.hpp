#pragma once
// A pretrained trunk (DESIGN.md section 5: the paper's ImageNet VGG16-bn, its first 9 layers
// frozen). scripts/convert_vgg16.py writes torchvision's vgg16_bn.features[:N] as safetensors
// under torchvision's own names, features.<i>.weight ...; the trunk is named as that same
// nn.Sequential (encoder.hpp: encoder.vgg.<i>.weight ...), so module i of the file is module i
// of the trunk, and only the prefix differs.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "trainer/model/config.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::model {

// The trunk's prefix among the model's state_dict keys (nvs_model.hpp, encoder.hpp).
inline constexpr const char* kTrunkPrefix = "encoder.vgg.";

struct PretrainedTrunk {
  std::string source;  // the file's "source" metadata (what it was converted from)
  size_t tensors = 0;  // loaded into the trunk
  size_t unused = 0;   // the file's tensors of modules past the trunk (a longer features prefix)
};

// Uploads the file's features.<i>.* into the trunk's tensors among params, buffers and counters
// (those named kTrunkPrefix + "<i>.*"). Every trunk tensor must be in the file with its shape,
// and every file tensor of the trunk's modules (0 .. the trunk's module count - 1) must have a
// place in it; tensors of later modules are left unused. num_batches_tracked is loaded when the
// file has it (an I64 scalar, as PyTorch keeps it) and otherwise left as it is: PyTorch never
// reads it at a fixed momentum. Everything is checked before anything is uploaded; a one-line
// nvs::Error names the file, the tensor and both shapes.
PretrainedTrunk load_trunk(const std::filesystem::path& file, const std::vector<Parameter*>& params,
                           const std::vector<Parameter*>& buffers, const std::vector<Counter*>& counters,
                           const TrunkConfig& trunk);

// Marks the trunk's parameters in its modules 0 .. modules - 1 untrainable (the optimizer is to
// be built after this, over the trainable ones); returns how many. Their batch norms still use
// and update batch statistics in training mode, as PyTorch's do under requires_grad = False.
size_t freeze_trunk(const std::vector<Parameter*>& params, int modules);

}  // namespace nvs::model
