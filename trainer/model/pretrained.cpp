#include "pretrained.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <set>
#include <utility>

#include "engine/error.hpp"
#include "engine/safetensors.hpp"

namespace nvs::model {

namespace {

namespace st = safetensors;
constexpr std::string_view kFilePrefix = "features.";

// "<i>.<key>" after `prefix`: the module index i and the rest, or nothing.
struct ModuleKey {
  int index = 0;
  std::string key;
};
std::optional<ModuleKey> module_key(const std::string& name, std::string_view prefix) {
  if (name.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  const char* first = name.data() + prefix.size();
  const char* last = name.data() + name.size();
  ModuleKey k;
  auto [end, ec] = std::from_chars(first, last, k.index);
  if (ec != std::errc() || end == first || end == last || *end != '.' || end + 1 == last) return std::nullopt;
  k.key.assign(end + 1, last);
  return k;
}

// The trunk's nn.Sequential length: conv, batch norm, activation per entry, pool per stage.
int module_count(const TrunkConfig& t) {
  int n = 0;
  for (const TrunkStage& s : t.stages) n += int(s.channels.size()) * (s.batch_norm ? 3 : 2) + (s.pool ? 1 : 0);
  return n;
}

// "16 16 | 32 32 | 64": the trunk's widths by stage, for the messages.
std::string widths(const TrunkConfig& t) {
  std::string s;
  for (size_t i = 0; i < t.stages.size(); ++i)
    for (size_t j = 0; j < t.stages[i].channels.size(); ++j) {
      if (i || j) s += j ? " " : " | ";
      s += std::to_string(t.stages[i].channels[j]);
    }
  return s;
}

std::string shape_of(const std::vector<int64_t>& s) { return s.empty() ? "a scalar" : shape_string(s); }

}  // namespace

PretrainedTrunk load_trunk(const std::filesystem::path& file, const std::vector<Parameter*>& params,
                           const std::vector<Parameter*>& buffers, const std::vector<Counter*>& counters,
                           const TrunkConfig& trunk) {
  const std::string where = file.string();
  const st::File f = st::read(file, st::Int64s::Exact);
  const int modules = module_count(trunk);
  const std::string model_note = " (the model's trunk has widths " + widths(trunk) + ")";

  // The model's trunk tensors by their name in the file, in the model's order (the first
  // mismatch reported is the first in the network).
  std::vector<std::pair<std::string, Parameter*>> floats;
  std::vector<std::pair<std::string, Counter*>> ints;
  std::set<std::string> ours;
  auto file_name = [&](const ModuleKey& k) {
    std::string name = std::string(kFilePrefix) + std::to_string(k.index) + "." + k.key;
    ours.insert(name);
    return name;
  };
  for (const std::vector<Parameter*>* list : {&params, &buffers})
    for (Parameter* p : *list)
      if (auto k = module_key(p->name, kTrunkPrefix)) floats.emplace_back(file_name(*k), p);
  for (Counter* c : counters)
    if (auto k = module_key(c->name, kTrunkPrefix)) ints.emplace_back(file_name(*k), c);
  if (floats.empty()) throw Error(where + ": the model has no trunk tensors named " + kTrunkPrefix + "<i>.*");

  for (const auto& [name, p] : floats) {
    auto it = f.tensors.find(name);
    if (it == f.tensors.end())
      throw Error(where + ": " + (f.int64_tensors.count(name) ? "tensor '" + name + "' is I64, not F32" : "no tensor '" + name + "'") +
                  " for the trunk's '" + p->name + "' (" + shape_string(p->value.shape()) + ")" + model_note);
    if (it->second.shape != p->value.shape())
      throw Error(where + ": tensor '" + name + "' is " + shape_of(it->second.shape) + " there but the trunk's '" + p->name + "' is " +
                  shape_string(p->value.shape()) + model_note);
    const std::vector<float>& v = it->second.data;
    if (!std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); }))
      throw Error(where + ": tensor '" + name + "' holds a non-finite value");
  }
  for (const auto& [name, c] : ints) {
    if (f.tensors.count(name)) throw Error(where + ": tensor '" + name + "' is F32, not I64 (PyTorch's num_batches_tracked)");
    auto it = f.int64_tensors.find(name);
    if (it != f.int64_tensors.end() && !it->second.shape.empty())
      throw Error(where + ": tensor '" + name + "' is " + shape_of(it->second.shape) + ", not a scalar");
  }

  PretrainedTrunk r;
  auto check_in_trunk = [&](const std::string& name) {  // a file tensor: ours, or past the trunk
    const auto k = module_key(name, kFilePrefix);
    if (!k)
      throw Error(where + ": tensor " + quote(name) + " is not a features.<i>.* tensor of a converted VGG (scripts/convert_vgg16.py)");
    if (k->index >= modules) return false;
    if (!ours.count(name))
      throw Error(where + ": tensor " + quote(name) + " has no place in the model's trunk: its module " + std::to_string(k->index) +
                  " has no " + quote(k->key) + model_note);
    return true;
  };
  for (const auto& [name, t] : f.tensors)
    if (!check_in_trunk(name)) ++r.unused;
  for (const auto& [name, t] : f.int64_tensors)
    if (!check_in_trunk(name)) ++r.unused;

  for (const auto& [name, p] : floats) p->value.upload(f.tensors.at(name).data), ++r.tensors;
  for (const auto& [name, c] : ints) {
    auto it = f.int64_tensors.find(name);
    if (it != f.int64_tensors.end()) c->value = it->second.data.at(0), ++r.tensors;
  }
  auto source = f.metadata.find("source");
  r.source = source != f.metadata.end() ? source->second : "no 'source' in its metadata";
  return r;
}

size_t freeze_trunk(const std::vector<Parameter*>& params, int modules) {
  size_t frozen = 0;
  for (Parameter* p : params) {
    const auto k = module_key(p->name, kTrunkPrefix);
    if (k && k->index < modules) p->trainable = false, ++frozen;
  }
  return frozen;
}

}  // namespace nvs::model
