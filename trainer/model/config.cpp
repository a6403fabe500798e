#include "config.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "engine/error.hpp"
#include "trainer/data/json_file.hpp"

namespace nvs::model {

namespace detail {
// The preset files' text, by name; generated from presets/*.json at build time.
const std::map<std::string, std::string_view>& embedded_presets();
}  // namespace detail

namespace {

using json = nlohmann::json;
using kernels::Act;

// One JSON object of a config being read: every key it holds must be read, so that a
// misspelt key is an error rather than a silently ignored setting.
class Reader {
 public:
  Reader(const json& j, std::string path, const std::string& where) : j_(j), path_(std::move(path)), where_(where) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw Error(where_ + ": '" + name(key) + "' " + problem);
  }
  void allow(const char* key) { seen_.insert(key); }

  const json& get(const char* key) {
    auto it = j_.find(key);
    if (it == j_.end()) fail(key, "is missing");
    seen_.insert(key);
    return *it;
  }
  int64_t integer(const char* key, int64_t lo, int64_t hi) {
    const json& v = get(key);
    if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX)) || v.get<int64_t>() < lo ||
        v.get<int64_t>() > hi)
      fail(key, "must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", not " + v.dump());
    return v.get<int64_t>();
  }
  int small_int(const char* key, int lo, int hi = INT_MAX) { return int(integer(key, lo, hi)); }
  uint64_t unsigned_integer(const char* key) {
    const json& v = get(key);
    if (!v.is_number_unsigned()) fail(key, "must be a non-negative integer, not " + v.dump());
    return v.get<uint64_t>();
  }
  double number(const char* key) {
    const json& v = get(key);
    if (!v.is_number()) fail(key, "must be a number, not " + v.dump());
    return v.get<double>();
  }
  double number_or(const char* key, double otherwise) { return j_.contains(key) ? number(key) : otherwise; }
  int small_int_or(const char* key, int otherwise, int lo, int hi) { return j_.contains(key) ? small_int(key, lo, hi) : otherwise; }
  bool boolean(const char* key) {
    const json& v = get(key);
    if (!v.is_boolean()) fail(key, "must be true or false, not " + v.dump());
    return v.get<bool>();
  }
  const std::string& string(const char* key) {
    const json& v = get(key);
    if (!v.is_string()) fail(key, "must be a string, not " + v.dump());
    return v.get_ref<const std::string&>();
  }
  // A non-empty list of channel counts.
  std::vector<int64_t> widths(const char* key) {
    const json& v = get(key);
    constexpr int64_t max_channels = 1 << 16;
    constexpr size_t max_layers = 16;
    bool ok = v.is_array() && !v.empty() && v.size() <= max_layers;
    for (const json& e : v) ok = ok && e.is_number_integer() && e.get<int64_t>() >= 1 && e.get<int64_t>() <= max_channels;
    if (!ok)
      fail(key, "must be an array of 1 to " + std::to_string(max_layers) + " integers from 1 to " + std::to_string(max_channels) +
                    ", not " + v.dump());
    return v.get<std::vector<int64_t>>();
  }
  Reader object(const char* key) {
    const json& v = get(key);
    if (!v.is_object()) fail(key, "must be an object, not " + v.dump());
    return Reader(v, name(key), where_);
  }
  const json& array(const char* key) {
    const json& v = get(key);
    if (!v.is_array() || v.empty()) fail(key, "must be a non-empty array, not " + v.dump());
    return v;
  }

  // Refuses the keys that nothing read.
  void finish() const {
    for (const auto& [key, value] : j_.items())
      if (!seen_.count(key)) throw Error(where_ + ": unknown key " + quote(name(key)));
  }
  std::string name(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

 private:
  const json& j_;
  std::string path_;
  const std::string& where_;
  std::set<std::string> seen_;
};

const char* mode_name(Mode m) { return m == Mode::Nvs ? "3d-nvs" : "pix2vox"; }

std::string sizes_string(const std::vector<int>& sizes) {
  std::string s;
  for (size_t i = 0; i < sizes.size(); ++i) s += (i ? " -> " : "") + std::to_string(sizes[i]);
  return s;
}

// How many modules of the trunk's nn.Sequential: conv, batch norm, activation, pool.
int trunk_module_count(const TrunkConfig& t) {
  int n = 0;
  for (const TrunkStage& s : t.stages) n += int(s.channels.size()) * (s.batch_norm ? 3 : 2) + (s.pool ? 1 : 0);
  return n;
}

void check_model(const ModelConfig& c, const std::string& where) {
  auto fail = [&](const std::string& key, const std::string& problem) { throw Error(where + ": '" + key + "' " + problem); };
  const std::vector<int> sizes = trunk_sizes(c);
  if (sizes.back() != 8)
    fail("trunk", "makes " + std::to_string(sizes.back()) + "x" + std::to_string(sizes.back()) + " maps from " +
                      std::to_string(c.image_size) + " px (" + sizes_string(sizes) + "), not the 8x8 the decoder needs");
  const int decoded = 2 << c.decoder.channels.size();
  if (c.voxel_dim != decoded)
    fail("voxel_dim", "is " + std::to_string(c.voxel_dim) + " but " + std::to_string(c.decoder.channels.size()) +
                          " decoder layers make " + std::to_string(decoded) + "^3 from 2^3");
  if (c.fusion.channels.back() != 1)
    fail("fusion.channels", "must end in 1 (the score map), not " + std::to_string(c.fusion.channels.back()));
  if (c.voxel_dim % (1 << c.refiner.channels.size()) != 0)
    fail("refiner.channels", "has " + std::to_string(c.refiner.channels.size()) + " layers, each halving the volume, but " +
                                 std::to_string(c.voxel_dim) + " is not divisible by 2^" + std::to_string(c.refiner.channels.size()));
  const int modules = trunk_module_count(c.trunk);
  if (c.training.frozen_trunk_layers > modules)
    fail("training.frozen_trunk_layers", "is " + std::to_string(c.training.frozen_trunk_layers) + " but the trunk's stages have " +
                                             std::to_string(modules) + " modules");
  if (c.training.seen_views >= c.views)
    fail("training.seen_views", "is " + std::to_string(c.training.seen_views) + " but must leave a view unseen of the " + std::to_string(c.views));
  if (c.mode == Mode::Pix2Vox && c.training.seen_views != 1) fail("training.seen_views", "must be 1 in pix2vox mode (pairs)");
  const AdamConfig& a = c.training.optimizer;
  if (!(a.lr > 0)) fail("training.optimizer.lr", "must be > 0");
  if (!(a.beta1 >= 0 && a.beta1 < 1)) fail("training.optimizer.beta1", "must be in [0, 1)");
  if (!(a.beta2 >= 0 && a.beta2 < 1)) fail("training.optimizer.beta2", "must be in [0, 1)");
  if (!(a.eps > 0)) fail("training.optimizer.eps", "must be > 0");
  if (!(a.weight_decay >= 0)) fail("training.optimizer.weight_decay", "must be >= 0");
  if (!(a.max_grad_norm >= 0)) fail("training.optimizer.max_grad_norm", "must be >= 0 (0: no clipping)");
}

// Conv2d/ConvTranspose FLOPs: 2 per multiply-add.
double conv(double cin, double cout, double kernel_volume, double out_points) { return 2 * cin * cout * kernel_volume * out_points; }

}  // namespace

kernels::OptimizerConfig AdamConfig::kernel() const {
  kernels::OptimizerConfig k;
  k.kind = kernels::OptimizerConfig::Adam;
  k.lr = float(lr), k.beta1 = float(beta1), k.beta2 = float(beta2), k.eps = float(eps);
  k.weight_decay = float(weight_decay), k.max_grad_norm = float(max_grad_norm);
  return k;
}

std::vector<int> trunk_sizes(const ModelConfig& c) {
  std::vector<int> sizes{c.image_size};
  int s = c.image_size;
  auto push = [&](int next) {
    s = std::max(next, 0);
    sizes.push_back(s);
    return s > 0;
  };
  for (const TrunkStage& st : c.trunk.stages)
    if (st.pool && !push(s / 2)) return sizes;  // 3x3 padding 1 keeps the size; MaxPool2d(2) floors
  const int p = c.trunk.head_padding, k = c.trunk.head_pool;
  if (!push(s + 2 * p - 2) || !push(s + 2 * p - 2)) return sizes;
  push(s >= k ? (s - k) / k + 1 : 0);  // MaxPool2d(k), floor mode
  return sizes;  // layer3 (1x1) keeps the size
}

FlopEstimate estimate_flops(const ModelConfig& c) {
  FlopEstimate f;
  const bool nvs = c.mode == Mode::Nvs;
  const double views = nvs ? c.views : 2, pairs = nvs ? c.views : 1;

  double trunk = 0, s = c.image_size;
  int64_t ch = 3;
  for (const TrunkStage& st : c.trunk.stages) {
    for (int64_t out : st.channels) trunk += conv(double(ch), double(out), 9, s * s), ch = out;
    if (st.pool) s = std::floor(s / 2);
  }
  const double head = double(c.trunk.head_channels), enc = double(c.trunk.encoder_channels);
  s += 2 * c.trunk.head_padding - 2;
  trunk += conv(double(ch), head, 9, s * s);
  s += 2 * c.trunk.head_padding - 2;
  trunk += conv(head, head, 9, s * s) + conv(head, enc, 1, 64);
  f.trunk = trunk * views;

  if (nvs) {
    const double hc = double(c.nvs_head.channels), hidden = double(c.nvs_head.fc_hidden);
    f.nvs_head = conv(enc, hc, 9, 16) + 2 * hc * 16 * hidden + 2 * hidden * c.views;
  }

  double decoder = 0, d = 2, in = enc * 8;
  for (int64_t out : c.decoder.channels) decoder += conv(in, double(out), 64, d * d * d), d *= 2, in = double(out);
  const double voxels = double(c.voxel_dim) * c.voxel_dim * c.voxel_dim;
  f.decoder = (decoder + conv(in, 1, 1, voxels)) * views;

  double fusion = 0;
  in = in + 1;  // the raw feature: the last map and the coarse volume
  for (int64_t out : c.fusion.channels) fusion += conv(in, double(out), 27, voxels), in = double(out);
  f.fusion = fusion * views;

  // Down: Conv3d k4 p2 makes side + 1, the pool halves it. Up: each ConvTranspose3d doubles.
  double refiner = 0;
  d = c.voxel_dim, in = 1;
  std::vector<double> widths{1};
  for (int64_t out : c.refiner.channels) {
    refiner += conv(in, double(out), 64, (d + 1) * (d + 1) * (d + 1));
    d = std::floor((d + 1) / 2), in = double(out), widths.push_back(in);
  }
  refiner += 2 * 2 * (in * d * d * d) * double(c.refiner.fc_hidden);
  for (size_t i = widths.size() - 1; i > 0; --i) refiner += conv(widths[i], widths[i - 1], 64, d * d * d), d *= 2;
  f.refiner = refiner * pairs;
  return f;
}

json to_json(const ModelConfig& c) {
  json stages = json::array();
  for (const TrunkStage& s : c.trunk.stages)
    stages.push_back({{"channels", s.channels},
                      {"batch_norm", s.batch_norm},
                      {"activation", s.activation == Act::Elu ? "elu" : "relu"},
                      {"pool", s.pool}});
  const TrainingConfig& t = c.training;
  const AdamConfig& a = t.optimizer;
  return {
      {"mode", mode_name(c.mode)},
      {"image_size", c.image_size},
      {"views", c.views},
      {"voxel_dim", c.voxel_dim},
      {"trunk",
       {{"stages", stages},
        {"head_channels", c.trunk.head_channels},
        {"head_padding", c.trunk.head_padding},
        {"head_pool", c.trunk.head_pool},
        {"encoder_channels", c.trunk.encoder_channels}}},
      {"nvs_head", {{"channels", c.nvs_head.channels}, {"fc_hidden", c.nvs_head.fc_hidden}}},
      {"decoder", {{"channels", c.decoder.channels}}},
      {"fusion", {{"channels", c.fusion.channels}}},
      {"refiner", {{"channels", c.refiner.channels}, {"fc_hidden", c.refiner.fc_hidden}}},
      {"training",
       {{"batch", t.batch},
        {"epochs", t.epochs},
        {"seed", t.seed},
        {"log_every", t.log_every},
        {"frozen_trunk_layers", t.frozen_trunk_layers},
        {"seen_views", t.seen_views},
        {"optimizer",
         {{"lr", a.lr},
          {"beta1", a.beta1},
          {"beta2", a.beta2},
          {"eps", a.eps},
          {"weight_decay", a.weight_decay},
          {"max_grad_norm", a.max_grad_norm},
          {"nvs_net_lr_scale", a.nvs_net_lr_scale}}}}},
  };
}

ModelConfig from_json(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": a config must be a JSON object, not " + std::string(j.type_name()));
  ModelConfig c;
  Reader r(j, "", where);
  r.allow("comment");
  if (j.contains("comment") && !j["comment"].is_string()) r.fail("comment", "must be a string");
  const std::string& mode = r.string("mode");
  if (mode != "3d-nvs" && mode != "pix2vox") r.fail("mode", "must be \"3d-nvs\" or \"pix2vox\", not \"" + mode + "\"");
  c.mode = mode == "3d-nvs" ? Mode::Nvs : Mode::Pix2Vox;
  c.image_size = r.small_int("image_size", 1, 4096);
  c.views = r.small_int("views", 2, 1024);
  c.voxel_dim = r.small_int("voxel_dim", 1, 1024);

  Reader trunk = r.object("trunk");
  const json& stages = trunk.array("stages");
  for (size_t i = 0; i < stages.size(); ++i) {
    const std::string key = "stages[" + std::to_string(i) + "]";
    if (!stages[i].is_object()) trunk.fail(key, "must be an object, not " + stages[i].dump());
    Reader s(stages[i], trunk.name(key), where);
    TrunkStage st;
    st.channels = s.widths("channels");
    st.batch_norm = s.boolean("batch_norm");
    const std::string& act = s.string("activation");
    if (act != "relu" && act != "elu") s.fail("activation", "must be \"relu\" or \"elu\", not \"" + act + "\"");
    st.activation = act == "elu" ? Act::Elu : Act::Relu;
    st.pool = s.boolean("pool");
    s.finish();
    c.trunk.stages.push_back(std::move(st));
  }
  c.trunk.head_channels = trunk.integer("head_channels", 1, 1 << 16);
  c.trunk.head_padding = trunk.small_int("head_padding", 0, 2);
  c.trunk.head_pool = trunk.small_int("head_pool", 1, 64);
  c.trunk.encoder_channels = trunk.integer("encoder_channels", 1, 1 << 16);
  trunk.finish();

  Reader head = r.object("nvs_head");
  c.nvs_head.channels = head.integer("channels", 1, 1 << 16);
  c.nvs_head.fc_hidden = head.integer("fc_hidden", 1, 1 << 16);
  head.finish();
  Reader decoder = r.object("decoder");
  c.decoder.channels = decoder.widths("channels");
  decoder.finish();
  Reader fusion = r.object("fusion");
  c.fusion.channels = fusion.widths("channels");
  fusion.finish();
  Reader refiner = r.object("refiner");
  c.refiner.channels = refiner.widths("channels");
  c.refiner.fc_hidden = refiner.integer("fc_hidden", 1, 1 << 16);
  refiner.finish();

  Reader training = r.object("training");
  TrainingConfig& t = c.training;
  t.batch = training.small_int("batch", 1, 1 << 16);
  t.epochs = training.small_int("epochs", 1);
  t.seed = training.unsigned_integer("seed");
  t.log_every = training.small_int("log_every", 1);
  t.frozen_trunk_layers = training.small_int("frozen_trunk_layers", 0);
  t.seen_views = training.small_int_or("seen_views", 1, 1, 1024);
  Reader adam = training.object("optimizer");
  AdamConfig& a = t.optimizer;
  a.lr = adam.number("lr"), a.beta1 = adam.number("beta1"), a.beta2 = adam.number("beta2"), a.eps = adam.number("eps");
  a.weight_decay = adam.number("weight_decay"), a.max_grad_norm = adam.number("max_grad_norm");
  a.nvs_net_lr_scale = adam.number_or("nvs_net_lr_scale", 1.0);
  if (!(a.nvs_net_lr_scale > 0)) adam.fail("nvs_net_lr_scale", "must be positive");
  adam.finish();
  training.finish();
  r.finish();

  check_model(c, where);
  return c;
}

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::embedded_presets()) names.push_back(name);
  return names;
}

namespace {

std::string known_presets() {
  std::string s;
  for (const auto& [name, text] : detail::embedded_presets()) s += (s.empty() ? "" : ", ") + name;
  return s;
}

// j's fields over those of the preset its "base" names (default_base when it names none;
// "": j is complete).
ModelConfig over_base(json j, const std::string& where, const std::string& default_base) {
  if (!j.is_object()) throw Error(where + ": a config must be a JSON object, not " + std::string(j.type_name()));
  std::string base = default_base;
  if (auto it = j.find("base"); it != j.end()) {
    if (!it->is_string() || !detail::embedded_presets().count(it->get<std::string>()))
      throw Error(where + ": 'base' must name a preset (" + known_presets() + "), not " + it->dump());
    base = it->get<std::string>();
    j.erase(it);
  }
  if (base.empty()) return from_json(j, where);
  json merged = to_json(preset(base));
  merged.merge_patch(j);
  return from_json(merged, where);
}

}  // namespace

ModelConfig preset(std::string_view name_or_file) {
  const auto& presets = detail::embedded_presets();
  if (auto it = presets.find(std::string(name_or_file)); it != presets.end())
    return over_base(json::parse(it->second), "preset '" + it->first + "'", "");
  const std::filesystem::path path(name_or_file);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error("'" + path.string() + "' is neither a preset (" + known_presets() + ") nor a config file");
  return over_base(data::read_json_file(path), path.string(), "small");
}

std::string default_preset_for(DeviceType type) {
  return type == DeviceType::Discrete || type == DeviceType::Integrated ? "paper" : "small";
}

}  // namespace nvs::model
