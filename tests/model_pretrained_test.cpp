// A pretrained trunk: a torchvision-named VGG features file (what scripts/convert_vgg16.py
// writes, here written from the VGG layer list alone, not from the model's names) loads into
// the trunk by module index, exactly; files of other widths or layouts are refused in one line
// naming the file, the tensor and both shapes, loading nothing; the frozen modules keep their
// weights bit for bit through Adam steps while the rest of the trunk trains.
#include "trainer/model/pretrained.hpp"

#include <limits>
#include <map>
#include <set>

#include "engine/error.hpp"
#include "engine/safetensors.hpp"
#include "kernels/optimizer.hpp"
#include "kernels/random.hpp"
#include "support.hpp"
#include "trainer/model/encoder.hpp"
#include "trainer/model/init.hpp"
#include "trainer/model/nvs_model.hpp"

using namespace nvs;
using namespace nvs::model;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

constexpr int M = 0;  // a max-pool in a VGG layer list

// torchvision's vgg*_bn `features` for a layer list (torchvision's cfgs: a width is a 3x3 conv,
// BatchNorm2d and ReLU, M a MaxPool2d), under its state_dict names, random values.
safetensors::File vgg_features(const std::vector<int>& layers, uint32_t seed) {
  safetensors::File f;
  int index = 0;
  int64_t in = 3;
  for (int width : layers) {
    if (width == M) {
      ++index;
      continue;
    }
    const std::string conv = "features." + std::to_string(index) + ".", bn = "features." + std::to_string(index + 1) + ".";
    f.tensors[conv + "weight"] = {{width, in, 3, 3}, test::random_values(size_t(width * in * 9), seed++)};
    f.tensors[conv + "bias"] = {{width}, test::random_values(size_t(width), seed++)};
    f.tensors[bn + "weight"] = {{width}, test::random_values(size_t(width), seed++, 0.5f, 1.5f)};
    f.tensors[bn + "bias"] = {{width}, test::random_values(size_t(width), seed++)};
    f.tensors[bn + "running_mean"] = {{width}, test::random_values(size_t(width), seed++)};
    f.tensors[bn + "running_var"] = {{width}, test::random_values(size_t(width), seed++, 0.5f, 2.0f)};
    f.int64_tensors[bn + "num_batches_tracked"] = {{}, {1000 + index}};
    index += 3, in = width;
  }
  f.metadata["source"] = "a test";
  return f;
}

// The trunk tensors' file names: encoder.vgg.<i>.<key> -> features.<i>.<key>.
std::string file_name(const std::string& name) { return "features." + name.substr(std::string(kTrunkPrefix).size()); }
bool in_trunk(const std::string& name) { return name.rfind(kTrunkPrefix, 0) == 0; }

// An encoder's tensors, as the whole model names them.
struct EncoderTensors {
  Encoder encoder;
  std::vector<Parameter*> params, buffers;
  std::vector<Counter*> counters;
  EncoderTensors(Context& ctx, int image_size, const TrunkConfig& trunk) : encoder(ctx, {1, 3, image_size, image_size}, trunk) {
    encoder.collect("encoder.", params, buffers);
    encoder.collect_counters("encoder.", counters);
  }
  PretrainedTrunk load(const fs::path& file, const TrunkConfig& trunk) { return load_trunk(file, params, buffers, counters, trunk); }
};

// The small preset's structure with a VGG-like trunk (two convolutions, a pool, one more: modules
// 0 conv, 1 bn, 2 relu, 3 conv, 4 bn, 5 relu, 6 pool, 7 conv, 8 bn, 9 relu) at a few channels, 32 px,
// 2 views; the first 4 modules frozen: conv 0, its batch norm, conv 3 (but not conv 3's batch norm).
ModelConfig tiny_vgg() {
  ModelConfig c = preset("small");
  c.image_size = 32;
  c.views = 2;
  c.trunk.stages = {{{8, 8}, true, kernels::Act::Relu, true}, {{16}, true, kernels::Act::Relu, false}};
  c.trunk.head_channels = 8;
  c.trunk.head_padding = 1;  // 16 -> 16 -> 16, pool 2 -> 8
  c.trunk.head_pool = 2;
  c.trunk.encoder_channels = 4;
  c.nvs_head = {8, 16};
  c.decoder.channels = {16, 8, 8, 8};
  c.fusion.channels = {4, 1};
  c.refiner = {{4, 8, 8}, 32};
  c.training.frozen_trunk_layers = 4;
  return c;
}
const std::vector<int> kTinyVgg = {8, 8, M, 16};
const std::vector<int> kVgg16Bn27 = {64, 64, M, 128, 128, M, 256, 256, 256, M, 512};  // features[:27]

}  // namespace

TEST_CASE("A converted VGG trunk loads by module index; the frozen modules keep their weights through Adam steps", "[model][conv]") {
  Context& ctx = test::context();
  const ModelConfig config = tiny_vgg();
  NvsModel model(ctx, config, 2);
  Tensor images = Tensor::empty(ctx, {2, 2, 3, 32, 32});
  std::vector<float> t(2 * 32768);
  for (size_t i = 0; i < t.size(); ++i) t[i] = (i / 977) % 3 == 0 ? 1.0f : 0.0f;
  Tensor voxels = Tensor::from(ctx, {2, 32768}, t);
  {
    Recorder rec(ctx);
    initialize(rec, model.parameters(), 3);
    initialize(rec, model.buffers(), 3);
    kernels::random_uniform(rec, images, 13, 0, -1.0f, 1.0f);
    rec.run();
  }

  // The file holds one conv and batch norm more than the trunk (a longer features prefix).
  test::ScratchDir dir("pretrained");
  std::vector<int> longer = kTinyVgg;
  longer.push_back(16);
  const safetensors::File file = vgg_features(longer, 7);
  safetensors::write(dir / "trunk.safetensors", file);
  std::map<std::string, std::vector<float>> before;  // everything outside the trunk
  for (const std::vector<Parameter*>* list : {&model.parameters(), &model.buffers()})
    for (Parameter* p : *list)
      if (!in_trunk(p->name)) before[p->name] = p->value.download();

  const PretrainedTrunk r = load_trunk(dir / "trunk.safetensors", model.parameters(), model.buffers(), model.counters(), config.trunk);
  CHECK(r.tensors == 3 * 7);  // per conv: weight, bias; per batch norm: weight, bias, mean, var, count
  CHECK(r.unused == 7);       // modules 10 and 11
  CHECK(r.source == "a test");
  size_t compared = 0;
  for (const std::vector<Parameter*>* list : {&model.parameters(), &model.buffers()})
    for (Parameter* p : *list) {
      INFO(p->name);
      if (in_trunk(p->name)) {
        CHECK(p->value.download() == file.tensors.at(file_name(p->name)).data);
        ++compared;
      } else {
        CHECK(p->value.download() == before.at(p->name));
      }
    }
  CHECK(compared == 3 * 6);
  for (Counter* c : model.counters())
    if (in_trunk(c->name)) CHECK(c->value == file.int64_tensors.at(file_name(c->name)).data[0]);

  const std::set<std::string> want_frozen = {"encoder.vgg.0.weight", "encoder.vgg.0.bias", "encoder.vgg.1.weight",
                                             "encoder.vgg.1.bias",   "encoder.vgg.3.weight", "encoder.vgg.3.bias"};
  CHECK(freeze_trunk(model.parameters(), config.training.frozen_trunk_layers) == want_frozen.size());
  std::set<std::string> frozen;
  std::vector<std::pair<Tensor, Tensor>> trained;
  for (Parameter* p : model.parameters()) {
    if (!p->trainable) frozen.insert(p->name);
    else trained.emplace_back(p->value, p->grad);
  }
  CHECK(frozen == want_frozen);
  kernels::OptimizerConfig oc;
  oc.lr = 1e-2f;
  kernels::Optimizer adam(ctx, oc, trained);
  const std::vector<float> mean_before = file.tensors.at("features.1.running_mean").data;
  for (int s = 1; s <= 3; ++s) {
    Recorder rec(ctx);
    model.record_step(rec, images, voxels, {1, 0});
    adam.step(rec, s);
    rec.run();
  }
  size_t trained_in_trunk = 0;
  for (Parameter* p : model.parameters()) {
    if (!in_trunk(p->name)) continue;
    INFO(p->name);
    const std::vector<float>& loaded = file.tensors.at(file_name(p->name)).data;
    if (p->trainable) {
      CHECK(p->value.download() != loaded);
      ++trained_in_trunk;
    } else {
      CHECK(p->value.download() == loaded);  // bit for bit
    }
  }
  CHECK(trained_in_trunk == 6);  // 4.weight, 4.bias, 7.weight, 7.bias, 8.weight, 8.bias
  // A frozen batch norm still normalises by, and tracks, the batch's statistics (PyTorch's
  // requires_grad = False in training mode).
  for (Parameter* b : model.buffers())
    if (b->name == "encoder.vgg.1.running_mean") CHECK(b->value.download() != mean_before);
  std::printf("pretrained trunk: %zu tensors loaded, %zu frozen, 3 Adam steps: frozen unchanged, %zu trunk tensors trained\n", r.tensors,
              frozen.size(), trained_in_trunk);
}

TEST_CASE("A trunk file of other widths or another layout is refused in one line naming the file, the tensor and both shapes",
          "[model]") {
  Context& ctx = test::context();
  test::ScratchDir dir("pretrained-refused");
  const fs::path vgg16 = dir / "vgg16_bn.safetensors", path = dir / "trunk.safetensors";
  safetensors::write(vgg16, vgg_features(kVgg16Bn27, 1));

  // The small preset's 16-channel first convolution against VGG16's 64.
  const TrunkConfig small = preset("small").trunk;
  EncoderTensors s(ctx, 64, small);
  const std::vector<float> untouched = s.params.front()->value.download();
  try {
    s.load(vgg16, small);
    FAIL("the small preset's trunk took VGG16's weights");
  } catch (const Error& e) {
    const std::string what = e.what();
    std::printf("refused: %s\n", what.c_str());
    CHECK_THAT(what, Contains(vgg16.string() + ": tensor 'features.0.weight' is 64x3x3x3 there but the trunk's 'encoder.vgg.0.weight' is 16x3x3x3"));
    CHECK_THAT(what, Contains("widths 16 16 | 32 32 | 64"));
    CHECK(what.find('\n') == std::string::npos);
  }
  CHECK(s.params.front()->value.download() == untouched);

  const TrunkConfig tiny = tiny_vgg().trunk;
  EncoderTensors e(ctx, 32, tiny);
  auto refused = [&](const safetensors::File& f, const std::string& message) {
    safetensors::write(path, f);
    INFO(message);
    CHECK_THROWS_WITH(e.load(path, tiny), Contains(path.string() + ": " + message));
  };
  safetensors::File f = vgg_features(kTinyVgg, 2);
  f.tensors.erase("features.8.running_var");
  refused(f, "no tensor 'features.8.running_var' for the trunk's 'encoder.vgg.8.running_var' (16)");
  f = vgg_features(kTinyVgg, 2);
  f.tensors["features.2.weight"] = {{8}, std::vector<float>(8, 1.0f)};  // module 2 is a ReLU
  refused(f, "tensor 'features.2.weight' has no place in the model's trunk: its module 2 has no 'weight'");
  f = vgg_features(kTinyVgg, 2);
  f.int64_tensors.erase("features.4.num_batches_tracked");
  f.tensors["features.4.num_batches_tracked"] = {{}, {3.0f}};
  refused(f, "tensor 'features.4.num_batches_tracked' is F32, not I64");
  f = vgg_features(kTinyVgg, 2);
  f.tensors["classifier.0.weight"] = {{2, 2}, {1, 2, 3, 4}};
  refused(f, "tensor 'classifier.0.weight' is not a features.<i>.* tensor");
  f = vgg_features(kTinyVgg, 2);
  f.tensors["features.3.bias"].data[5] = std::numeric_limits<float>::quiet_NaN();
  refused(f, "tensor 'features.3.bias' holds a non-finite value");

  // A file without num_batches_tracked (PyTorch never reads it at a fixed momentum) still loads.
  f = vgg_features(kTinyVgg, 2);
  f.int64_tensors.clear();
  safetensors::write(path, f);
  CHECK(e.load(path, tiny).tensors == 3 * 6);
}

TEST_CASE("The paper's trunk takes VGG16-bn features[:27]; its 9 frozen modules are conv1_1 .. conv2_1 and their batch norms", "[model]") {
  Context& ctx = test::context();
  const ModelConfig paper = preset("paper");
  test::ScratchDir dir("pretrained-paper");
  const safetensors::File file = vgg_features(kVgg16Bn27, 5);
  safetensors::write(dir / "vgg16_bn.safetensors", file);
  EncoderTensors e(ctx, paper.image_size, paper.trunk);
  const PretrainedTrunk r = e.load(dir / "vgg16_bn.safetensors", paper.trunk);
  CHECK(r.tensors == 8 * 7);  // what scripts/convert_vgg16.py --layers 27 writes: 56 tensors
  CHECK(r.unused == 0);
  for (const std::vector<Parameter*>* list : {&e.params, &e.buffers})
    for (Parameter* p : *list)
      if (in_trunk(p->name)) {
        INFO(p->name);
        CHECK(p->value.download() == file.tensors.at(file_name(p->name)).data);
      }
  CHECK(freeze_trunk(e.params, paper.training.frozen_trunk_layers) == 12);
  std::set<std::string> frozen;
  for (Parameter* p : e.params)
    if (!p->trainable) frozen.insert(p->name.substr(std::string(kTrunkPrefix).size()));
  CHECK(frozen == std::set<std::string>{"0.weight", "0.bias", "1.weight", "1.bias", "3.weight", "3.bias",
                                        "4.weight", "4.bias", "7.weight", "7.bias", "8.weight", "8.bias"});
}
