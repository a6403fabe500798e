// The model's config: the presets are DESIGN.md section 5's sizes (and small's budget), JSON
// round trips, files override presets, and every bad value is a one-line error naming the
// file and the key.
#include "trainer/model/config.hpp"

#include <unistd.h>

#include <fstream>

#include "engine/error.hpp"
#include "support.hpp"

using namespace nvs;
using namespace nvs::model;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

const fs::path kPresetDir = fs::path(NVS_REFERENCE_DIR) / ".." / ".." / "presets";

fs::path write_file(const test::ScratchDir& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

// The message from_json gives small's JSON with `change` applied (a JSON merge patch).
std::string error_for(const json& change) {
  json j = to_json(preset("small"));
  j.merge_patch(change);
  try {
    from_json(j, "x.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("presets load from the binary, from any directory, and match presets/*.json", "[config]") {
  const std::vector<std::string> names = preset_names();
  CHECK(names == std::vector<std::string>{"paper", "pix2vox", "small"});
  const fs::path cwd = fs::current_path();
  test::ScratchDir elsewhere("config-cwd");
  fs::current_path(elsewhere.path);
  std::vector<ModelConfig> loaded;
  for (const std::string& name : names) loaded.push_back(preset(name));
  fs::current_path(cwd);
  for (size_t i = 0; i < loaded.size(); ++i) {
    const std::string& name = names[i];
    INFO(name);
    CHECK(preset((kPresetDir / (name + ".json")).string()) == loaded[i]);  // the build embedded the current files
    CHECK(from_json(to_json(loaded[i]), name) == loaded[i]);
    CHECK(to_json(from_json(to_json(loaded[i]), name)) == to_json(loaded[i]));
  }
  CHECK(default_preset_for(DeviceType::Cpu) == "small");
  CHECK(default_preset_for(DeviceType::Discrete) == "paper");
  CHECK(default_preset_for(DeviceType::Integrated) == "paper");
}

TEST_CASE("the paper preset is DESIGN.md's model", "[config]") {
  const ModelConfig c = preset("paper");
  CHECK(c.mode == Mode::Nvs);
  CHECK(c.image_size == 228);
  CHECK(c.views == 11);
  CHECK(c.voxel_dim == 32);
  // vgg16_bn features[:27]: 8 convolutions, 3 pools, 27 modules; then Pix2Vox-A's head.
  int convs = 0;
  for (const TrunkStage& s : c.trunk.stages) convs += int(s.channels.size());
  CHECK(convs == 8);
  CHECK(c.trunk.stages.back().channels.back() == 512);
  CHECK(trunk_sizes(c) == std::vector<int>{228, 114, 57, 28, 26, 24, 8});
  CHECK(c.trunk.head_channels == 512);
  CHECK(c.trunk.encoder_channels * 8 == 2048);  // the decoder's 2048 x 2^3
  CHECK(c.nvs_head.channels * 16 == 4096);
  CHECK(c.nvs_head.fc_hidden == 128);
  CHECK(c.decoder.channels == std::vector<int64_t>{512, 128, 32, 8});
  CHECK(c.fusion.channels == std::vector<int64_t>{16, 8, 4, 2, 1});
  CHECK(c.refiner.channels == std::vector<int64_t>{32, 64, 128});
  CHECK(c.refiner.fc_hidden == 2048);
  CHECK(c.training.batch == 8);
  CHECK(c.training.epochs == 20);
  CHECK(c.training.frozen_trunk_layers == 9);
  CHECK(c.training.optimizer.lr == 1e-4);
  CHECK(c.training.optimizer.kernel().lr == 1e-4f);
  CHECK(c.training.optimizer.kernel().kind == kernels::OptimizerConfig::Adam);

  // DESIGN.md's budget, module by module (forward, per view or pair).
  const FlopEstimate f = estimate_flops(c);
  CHECK(f.trunk / 11 == Approx(27.1e9).epsilon(0.01));  // VGG part 21.2 + head 5.9
  CHECK(f.decoder / 11 == Approx(2.01e9).epsilon(0.01));
  CHECK(f.fusion / 11 == Approx(0.556e9).epsilon(0.01));
  CHECK(f.refiner / 11 == Approx(2.48e9).epsilon(0.01));
  CHECK(f.forward() == Approx(354e9).epsilon(0.01));
}

TEST_CASE("the small preset keeps the structure at about 11 GFLOP a training step", "[config]") {
  const ModelConfig small = preset("small"), paper = preset("paper");
  CHECK(small.image_size == 64);
  CHECK(trunk_sizes(small) == std::vector<int>{64, 32, 16, 16, 16, 8});
  CHECK(small.voxel_dim == paper.voxel_dim);
  CHECK(small.views == paper.views);
  CHECK(small.decoder.channels.size() == paper.decoder.channels.size());
  CHECK(small.decoder.channels.back() == paper.decoder.channels.back());  // the same 9-channel raw feature
  CHECK(small.fusion.channels.back() == 1);
  CHECK(small.refiner.channels.size() == paper.refiner.channels.size());
  const double step = 3 * estimate_flops(small).forward();
  CHECK(step > 10e9);
  CHECK(step < 12e9);

  // pix2vox: the same reconstructor, trained on pairs; it spends no FLOPs on NVS-Net.
  ModelConfig p2v = preset("pix2vox");
  CHECK(p2v.mode == Mode::Pix2Vox);
  CHECK(estimate_flops(p2v).nvs_head == 0);
  CHECK(estimate_flops(p2v).refiner == Approx(estimate_flops(small).refiner / 11));
  p2v.mode = Mode::Nvs;
  CHECK(p2v == small);
}

TEST_CASE("a config file overrides its base preset field by field", "[config]") {
  test::ScratchDir dir("config");
  const ModelConfig paper = preset("paper");

  ModelConfig c = preset(write_file(dir, "a.json", R"({"base": "paper", "training": {"batch": 2, "optimizer": {"lr": 0.001}}})").string());
  CHECK(c.training.batch == 2);
  CHECK(c.training.optimizer.lr == 1e-3);
  CHECK(c.training.optimizer.beta2 == paper.training.optimizer.beta2);
  c.training.batch = paper.training.batch, c.training.optimizer.lr = paper.training.optimizer.lr;
  CHECK(c == paper);

  // No base: small's. Arrays replace the base's.
  c = preset(write_file(dir, "b.json", R"({"comment": "narrower", "decoder": {"channels": [32, 16, 8, 4]}})").string());
  CHECK(c.decoder.channels == std::vector<int64_t>{32, 16, 8, 4});
  CHECK(c.image_size == 64);

  const std::string bad_base = write_file(dir, "c.json", R"({"base": "huge"})").string();
  CHECK_THROWS_WITH(preset(bad_base), bad_base + ": 'base' must name a preset (paper, pix2vox, small), not \"huge\"");
  // A config names no files: a base that is another config file, even a valid one, is refused.
  const std::string a_file = (dir / "a.json").string();
  const std::string file_base = write_file(dir, "g.json", nlohmann::json{{"base", a_file}}.dump()).string();
  CHECK_THROWS_WITH(preset(file_base), file_base + ": 'base' must name a preset (paper, pix2vox, small), not " + nlohmann::json(a_file).dump());
  const std::string unknown = write_file(dir, "d.json", R"({"training": {"optimiser": {}}})").string();
  CHECK_THROWS_WITH(preset(unknown), unknown + ": unknown key 'training.optimiser'");
  const std::string broken = write_file(dir, "e.json", "{\"batch\": }").string();
  CHECK_THROWS_WITH(preset(broken), StartsWith(broken + ": not valid JSON"));
  const std::string array = write_file(dir, "f.json", "[1]").string();
  CHECK_THROWS_WITH(preset(array), array + ": a config must be a JSON object, not array");
  const std::string shrunk = write_file(dir, "g.json", R"({"image_size": 60})").string();
  CHECK_THROWS_WITH(preset(shrunk), StartsWith(shrunk + ": 'trunk' makes 7x7 maps from 60 px"));
  CHECK_THROWS_WITH(preset("huge"), "'huge' is neither a preset (paper, pix2vox, small) nor a config file");
}

TEST_CASE("config errors name the key and the problem", "[config]") {
  CHECK(error_for(json::object()) == "");
  CHECK(error_for({{"colour", 1}}) == "x.json: unknown key 'colour'");
  CHECK(error_for({{"refiner", {{"depth", 3}}}}) == "x.json: unknown key 'refiner.depth'");
  CHECK(error_for({{"views", nullptr}}) == "x.json: 'views' is missing");
  CHECK(error_for({{"views", "11"}}) == "x.json: 'views' must be an integer from 2 to 1024, not \"11\"");
  CHECK(error_for({{"views", 1}}) == "x.json: 'views' must be an integer from 2 to 1024, not 1");
  CHECK(error_for({{"image_size", 6.5}}) == "x.json: 'image_size' must be an integer from 1 to 4096, not 6.5");
  CHECK(error_for({{"mode", "nvs"}}) == "x.json: 'mode' must be \"3d-nvs\" or \"pix2vox\", not \"nvs\"");
  CHECK(error_for({{"comment", 3}}) == "x.json: 'comment' must be a string");
  CHECK(error_for({{"training", {{"seed", -1}}}}) == "x.json: 'training.seed' must be a non-negative integer, not -1");
  CHECK(error_for({{"training", {{"optimizer", {{"lr", 0}}}}}}) == "x.json: 'training.optimizer.lr' must be > 0");
  CHECK(error_for({{"training", {{"optimizer", {{"beta2", 1}}}}}}) == "x.json: 'training.optimizer.beta2' must be in [0, 1)");
  CHECK(error_for({{"training", {{"optimizer", {{"eps", "small"}}}}}}) == "x.json: 'training.optimizer.eps' must be a number, not \"small\"");
  CHECK(error_for({{"training", {{"frozen_trunk_layers", 18}}}}) ==
        "x.json: 'training.frozen_trunk_layers' is 18 but the trunk's stages have 17 modules");
  CHECK(error_for({{"decoder", {{"channels", json::array()}}}}) ==
        "x.json: 'decoder.channels' must be an array of 1 to 16 integers from 1 to 65536, not []");
  CHECK(error_for({{"decoder", {{"channels", {64, 0, 8, 8}}}}}) ==
        "x.json: 'decoder.channels' must be an array of 1 to 16 integers from 1 to 65536, not [64,0,8,8]");
  CHECK(error_for({{"decoder", {{"channels", {64, 16, 8}}}}}) == "x.json: 'voxel_dim' is 32 but 3 decoder layers make 16^3 from 2^3");
  CHECK(error_for({{"fusion", {{"channels", {8, 2}}}}}) == "x.json: 'fusion.channels' must end in 1 (the score map), not 2");
  CHECK(error_for({{"training", {{"seen_views", 4}}}}) == "");
  CHECK(error_for({{"training", {{"seen_views", 11}}}}) == "x.json: 'training.seen_views' is 11 but must leave a view unseen of the 11");
  CHECK(error_for({{"training", {{"seen_views", 0}}}}) == "x.json: 'training.seen_views' must be an integer from 1 to 1024, not 0");
  CHECK(error_for({{"mode", "pix2vox"}, {"training", {{"seen_views", 2}}}}) == "x.json: 'training.seen_views' must be 1 in pix2vox mode (pairs)");
  CHECK(error_for({{"refiner", {{"channels", {1, 2, 3, 4, 5, 6}}}}}) ==
        "x.json: 'refiner.channels' has 6 layers, each halving the volume, but 32 is not divisible by 2^6");
  CHECK(error_for({{"trunk", {{"head_pool", 3}}}}) ==
        "x.json: 'trunk' makes 5x5 maps from 64 px (64 -> 32 -> 16 -> 16 -> 16 -> 5), not the 8x8 the decoder needs");
  auto stage = [](const std::string& fields) { return json::parse(R"({"trunk": {"stages": [{"channels": [8], )" + fields + "}]}}"); };
  CHECK(error_for(stage(R"("batch_norm": true, "activation": "relu", "pool": true)")) ==
        "x.json: 'trunk' makes 16x16 maps from 64 px (64 -> 32 -> 32 -> 32 -> 16), not the 8x8 the decoder needs");
  CHECK(error_for(stage(R"("batch_norm": 1, "activation": "relu", "pool": true)")) ==
        "x.json: 'trunk.stages[0].batch_norm' must be true or false, not 1");
  CHECK(error_for(stage(R"("batch_norm": true, "activation": "gelu", "pool": true)")) ==
        "x.json: 'trunk.stages[0].activation' must be \"relu\" or \"elu\", not \"gelu\"");
  CHECK(error_for(stage(R"("batch_norm": true, "activation": "elu")")) == "x.json: 'trunk.stages[0].pool' is missing");
  CHECK(error_for(stage(R"("batch_norm": true, "activation": "elu", "pool": false, "dropout": 0.5)")) ==
        "x.json: unknown key 'trunk.stages[0].dropout'");
  CHECK(error_for(json::parse(R"({"trunk": {"stages": [7]}})")) == "x.json: 'trunk.stages[0]' must be an object, not 7");
  CHECK(error_for({{"trunk", "vgg"}}) == "x.json: 'trunk' must be an object, not \"vgg\"");
  // A trunk that pools itself away stops the size chain at 0.
  json tiny = {{"image_size", 2}};
  CHECK(error_for(tiny) == "x.json: 'trunk' makes 0x0 maps from 2 px (2 -> 1 -> 0), not the 8x8 the decoder needs");
}
