// Checkpoints: parameters, buffers, counters and Adam's moments round-trip bit for bit through
// the file, under PyTorch's names and dtypes; broken, foreign and mismatched checkpoints are
// refused in one line naming the file; a failed save leaves the previous checkpoint readable.
#include "trainer/model/checkpoint.hpp"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <csignal>
#include <cstring>
#include <fstream>
#include <memory>

#include "engine/error.hpp"
#include "support.hpp"

using namespace nvs;
using namespace nvs::model;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {

// A stand-in for a model: a conv's weight and bias, a batch norm's parameters, statistics and
// counter, a linear layer, and Adam over the trainable ones. `width` changes its shapes.
struct Toy {
  std::vector<Parameter> params, buffers;
  std::vector<Counter> counters;
  std::unique_ptr<kernels::Optimizer> adam;

  explicit Toy(int64_t width, bool extra_layer = false) {
    Context& ctx = test::context();
    auto param = [&](const std::string& name, const Shape& shape) {
      params.push_back(make_parameter(ctx, shape, {}));
      params.back().name = name;
    };
    param("trunk.0.weight", {width, 3, 3, 3});
    param("trunk.0.bias", {width});
    param("trunk.1.weight", {width});
    param("trunk.1.bias", {width});
    param("head.weight", {64, width * 16});
    if (extra_layer) param("head2.weight", {11, 64});
    for (const char* name : {"trunk.1.running_mean", "trunk.1.running_var"}) {
      buffers.push_back(make_buffer(ctx, {width}, {}));
      buffers.back().name = name;
    }
    counters.push_back({"trunk.1.num_batches_tracked", 0});
    std::vector<std::pair<Tensor, Tensor>> trainable;
    for (Parameter& p : params) trainable.emplace_back(p.value, p.grad);
    adam = std::make_unique<kernels::Optimizer>(ctx, kernels::OptimizerConfig{}, trainable);
  }

  TrainingState state() {
    TrainingState s;
    for (Parameter& p : params) s.params.push_back(&p);
    for (Parameter& p : buffers) s.buffers.push_back(&p);
    for (Counter& c : counters) s.counters.push_back(&c);
    s.optimizer = adam->slots();
    return s;
  }

  std::vector<Tensor> tensors() {
    std::vector<Tensor> all;
    for (Parameter& p : params) all.push_back(p.value);
    for (Parameter& p : buffers) all.push_back(p.value);
    for (kernels::ParamSlot& s : adam->slots()) all.push_back(s.m), all.push_back(s.v);
    return all;
  }

  // Every float bit pattern is possible, NaN payloads and denormals included.
  void randomize(uint32_t seed) {
    std::mt19937 rng(seed);
    for (Tensor& t : tensors()) {
      std::vector<float> v(size_t(t.numel()));
      for (float& x : v) x = std::bit_cast<float>(uint32_t(rng()));
      t.upload(v);
    }
    counters[0].value = (int64_t(1) << 53) + 3 + seed;  // past float's and double's integers
  }
};

bool same_bits(const Tensor& a, const Tensor& b) {
  const std::vector<float> x = a.download(), y = b.download();
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
}

CheckpointInfo info_for(const ModelConfig& config) {
  CheckpointInfo info;
  info.step = 1234;
  info.epoch = 5;
  info.config = config;
  info.trainer = {{"rng", {1, 2, 3}}, {"loader", {{"epoch", 5}, {"batch", 17}}}};
  return info;
}

std::string restore_error(const fs::path& p, Toy& into, const ModelConfig& running) {
  try {
    restore_checkpoint(load_checkpoint(p), into.state(), running);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Holds the process's file size limit low, as a full disk would stop a write half way.
struct FileSizeLimit {
  rlimit old{};
  void (*old_handler)(int);
  explicit FileSizeLimit(rlim_t bytes) {
    REQUIRE(::getrlimit(RLIMIT_FSIZE, &old) == 0);
    old_handler = std::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead
    rlimit low = old;
    low.rlim_cur = bytes;
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &low) == 0);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, old_handler);
  }
};

}  // namespace

TEST_CASE("a checkpoint round-trips every tensor bit for bit under PyTorch's names", "[checkpoint]") {
  test::ScratchDir dir("checkpoint");
  const fs::path p = dir / "last.safetensors";
  const ModelConfig config = preset("small");
  Toy saved(4);
  saved.randomize(1);
  save_checkpoint(p, saved.state(), info_for(config));

  const Checkpoint ckpt = load_checkpoint(p);
  CHECK(ckpt.path == p);
  CHECK(ckpt.info.step == 1234);
  CHECK(ckpt.info.epoch == 5);
  CHECK(ckpt.info.config == config);
  CHECK(ckpt.info.trainer == info_for(config).trainer);

  Toy restored(4);
  restore_checkpoint(ckpt, restored.state(), config);
  const std::vector<Tensor> a = saved.tensors(), b = restored.tensors();
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    INFO("tensor " << i);
    CHECK(same_bits(a[i], b[i]));
  }
  CHECK(restored.counters[0].value == saved.counters[0].value);

  // What PyTorch's safetensors.torch.load_file sees: the state_dict's keys, F32 tensors, an
  // I64 scalar counter, Adam's state beside them.
  const safetensors::File f = safetensors::read(p, safetensors::Int64s::Exact);
  CHECK(f.tensors.count("trunk.0.weight"));
  CHECK(f.tensors.at("trunk.0.weight").shape == Shape{4, 3, 3, 3});
  CHECK(f.tensors.count("trunk.1.running_var"));
  CHECK(f.tensors.count("optimizer.head.weight.exp_avg"));
  CHECK(f.tensors.count("optimizer.trunk.0.bias.exp_avg_sq"));
  CHECK(f.tensors.size() == 5 + 2 + 2 * 5);
  REQUIRE(f.int64_tensors.count("trunk.1.num_batches_tracked"));
  CHECK(f.int64_tensors.at("trunk.1.num_batches_tracked").shape.empty());
  CHECK(f.int64_tensors.at("trunk.1.num_batches_tracked").data == std::vector<int64_t>{saved.counters[0].value});
  CHECK(from_json(nlohmann::json::parse(f.metadata.at("config")), "config") == config);

  // A training field may change on resume (more epochs, another batch size); the model's may not.
  ModelConfig longer = config;
  longer.training.epochs = 40;
  CHECK(restore_error(p, restored, longer) == "");

  // Inference restores the model alone and ignores the optimizer's tensors.
  Toy model_only(4);
  TrainingState s = model_only.state();
  s.optimizer = {};
  restore_checkpoint(ckpt, s, config);
  CHECK(same_bits(model_only.params[0].value, saved.params[0].value));
  CHECK(!same_bits(model_only.adam->slots()[0].m, saved.adam->slots()[0].m));
  // A model-only checkpoint does not resume training.
  save_checkpoint(dir / "weights.safetensors", s, info_for(config));
  CHECK_THROWS_WITH(restore_checkpoint(load_checkpoint(dir / "weights.safetensors"), restored.state(), config),
                    (dir / "weights.safetensors").string() + ": no tensor 'optimizer.head.weight.exp_avg'");
}

TEST_CASE("checkpoints of another model, broken or foreign files are refused", "[checkpoint]") {
  test::ScratchDir dir("checkpoint");
  const fs::path p = dir / "last.safetensors";
  const ModelConfig small = preset("small");
  Toy saved(4);
  saved.randomize(2);
  save_checkpoint(p, saved.state(), info_for(small));

  SECTION("another preset: the config field and the first tensor that differ") {
    Toy wider(6);
    CHECK(restore_error(p, wider, preset("paper")) ==
          p.string() + ": made for another model: 'decoder.channels[0]' is 64 there, 512 here; tensor 'head.weight' is 64x64 there, "
                       "64x96 here");
    ModelConfig narrow = small;
    narrow.decoder.channels[1] = 8;
    CHECK(restore_error(p, saved, narrow) == p.string() + ": made for another model: 'decoder.channels[1]' is 16 there, 8 here");
  }

  SECTION("wrong shapes, missing and extra tensors; nothing is uploaded") {
    Toy wider(6);
    wider.randomize(3);
    const std::vector<float> before = wider.params[0].value.download();
    CHECK(restore_error(p, wider, small) == p.string() + ": tensor 'head.weight' is 64x64, not 64x96");
    CHECK(wider.params[0].value.download() == before);
    Toy bigger(4, /*extra_layer=*/true);
    CHECK(restore_error(p, bigger, small) == p.string() + ": no tensor 'head2.weight'");
    Toy smaller(4);
    smaller.params.pop_back();  // no head.weight, nor its Adam slot
    smaller.adam = std::make_unique<kernels::Optimizer>(
        test::context(), kernels::OptimizerConfig{},
        std::vector<std::pair<Tensor, Tensor>>{{smaller.params[0].value, smaller.params[0].grad}});
    CHECK(restore_error(p, smaller, small) == p.string() + ": tensor 'head.weight' is not part of this model (nor are 8 more)");
  }

  SECTION("a truncated file: the reader's error, naming the file") {
    const std::string bytes = read_bytes(p);
    std::ofstream(dir / "cut.safetensors", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    CHECK_THROWS_WITH(load_checkpoint(dir / "cut.safetensors"), StartsWith((dir / "cut.safetensors").string() + ": ") &&
                                                                    Contains("is the file truncated?"));
  }

  SECTION("a safetensors file that is no checkpoint, or whose metadata is broken") {
    safetensors::File f;
    f.tensors["trunk.0.weight"] = {{1}, {1.0f}};
    safetensors::write(dir / "weights.safetensors", f);
    CHECK_THROWS_WITH(load_checkpoint(dir / "weights.safetensors"),
                      (dir / "weights.safetensors").string() + ": not a checkpoint of this program: its metadata has no 'step'");
    f.metadata = {{"step", "12x"}, {"epoch", "1"}, {"config", "{}"}, {"trainer", "{}"}};
    safetensors::write(dir / "bad.safetensors", f);
    CHECK_THROWS_WITH(load_checkpoint(dir / "bad.safetensors"), Contains("metadata 'step' is '12x', not a count"));
    f.metadata["step"] = "12";
    safetensors::write(dir / "bad.safetensors", f);
    CHECK_THROWS_WITH(load_checkpoint(dir / "bad.safetensors"),
                      (dir / "bad.safetensors").string() + " (metadata 'config'): 'mode' is missing");
    f.metadata["config"] = to_json(small).dump();
    f.metadata["trainer"] = "{";
    safetensors::write(dir / "bad.safetensors", f);
    CHECK_THROWS_WITH(load_checkpoint(dir / "bad.safetensors"), (dir / "bad.safetensors").string() + ": metadata 'trainer' is not valid JSON");
  }
}

TEST_CASE("a failed save leaves the previous checkpoint intact", "[checkpoint]") {
  test::ScratchDir dir("checkpoint");
  const fs::path p = dir / "last.safetensors";
  const ModelConfig small = preset("small");
  Toy first(4), second(4);
  first.randomize(4);
  second.randomize(5);
  second.params.push_back(make_parameter(test::context(), {64, 64}, {}));  // a file over the limit below
  second.params.back().name = "big.weight";
  save_checkpoint(p, first.state(), info_for(small));
  const std::string before = read_bytes(p);

  {
    FileSizeLimit limit(4096);  // as a full disk
    CHECK_THROWS_WITH(save_checkpoint(p, second.state(), info_for(small)), StartsWith(p.string() + ": cannot write: "));
  }
  if (::geteuid() != 0) {  // root writes into a read-only directory
    fs::permissions(dir.path, fs::perms::owner_read | fs::perms::owner_exec);
    CHECK_THROWS_WITH(save_checkpoint(p, second.state(), info_for(small)), StartsWith(p.string() + ": cannot create"));
    fs::permissions(dir.path, fs::perms::owner_all);
  }

  CHECK(read_bytes(p) == before);
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);  // no temporary file left
  Toy restored(4);
  restore_checkpoint(load_checkpoint(p), restored.state(), small);
  CHECK(same_bits(restored.params[4].value, first.params[4].value));
}
