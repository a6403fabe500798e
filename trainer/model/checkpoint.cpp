#include "checkpoint.hpp"

#include <algorithm>
#include <cmath>

#include <charconv>
#include <map>

#include "engine/error.hpp"

namespace nvs::model {

namespace {

using json = nlohmann::json;
namespace st = safetensors;

// The tensors a state holds, by checkpoint name; the same names for saving and restoring.
struct Layout {
  std::map<std::string, const Tensor*> floats;
  std::map<std::string, Counter*> counters;
};

Layout layout(const TrainingState& s, const std::string& where) {
  Layout l;
  auto unique = [&](const std::string& name) {
    if (name.empty()) throw Error(where + ": a tensor of the model has no name (Layer::collect names them)");
    if (l.floats.count(name) || l.counters.count(name)) throw Error(where + ": the model names two tensors '" + name + "'");
  };
  auto add = [&](const std::string& name, const Tensor& t) {
    unique(name);
    l.floats[name] = &t;
  };
  for (const Parameter* p : s.params) add(p->name, p->value);
  for (const Parameter* p : s.buffers) add(p->name, p->value);
  for (Counter* c : s.counters) unique(c->name), l.counters[c->name] = c;
  for (const kernels::ParamSlot& slot : s.optimizer) {
    // The slot's parameter is the one whose storage it updates.
    const Parameter* owner = nullptr;
    for (const Parameter* p : s.params)
      if (p->value.buffer() == slot.param.buffer() && p->value.byte_offset() == slot.param.byte_offset()) owner = p;
    if (!owner) throw Error(where + ": an optimizer slot (" + shape_string(slot.param.shape()) + ") updates no parameter of the model");
    add("optimizer." + owner->name + ".exp_avg", slot.m);
    if (slot.v.defined()) add("optimizer." + owner->name + ".exp_avg_sq", slot.v);
  }
  return l;
}

std::string shape_of(const std::vector<int64_t>& s) { return s.empty() ? "a scalar" : shape_string(s); }

// The first place where two JSON values differ, as "'key' is A there, B here".
std::string first_difference(const json& there, const json& here, const std::string& key) {
  if (there.is_object() && here.is_object()) {
    for (const auto& [k, v] : there.items()) {
      const std::string sub = key.empty() ? k : key + "." + k;
      if (!here.contains(k)) return "'" + sub + "' is " + v.dump() + " there, missing here";
      if (v != here[k]) return first_difference(v, here[k], sub);
    }
    for (const auto& [k, v] : here.items())
      if (!there.contains(k)) return "'" + (key.empty() ? k : key + "." + k) + "' is missing there, " + v.dump() + " here";
  }
  if (there.is_array() && here.is_array() && there.size() == here.size())
    for (size_t i = 0; i < there.size(); ++i)
      if (there[i] != here[i]) return first_difference(there[i], here[i], key + "[" + std::to_string(i) + "]");
  return "'" + key + "' is " + there.dump() + " there, " + here.dump() + " here";
}

const std::string& metadata(const Checkpoint& c, const char* key) {
  auto it = c.file.metadata.find(key);
  if (it == c.file.metadata.end())
    throw Error(c.path.string() + ": not a checkpoint of this program: its metadata has no '" + key + "'");
  return it->second;
}

int64_t metadata_int(const Checkpoint& c, const char* key) {
  const std::string& text = metadata(c, key);
  int64_t v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || v < 0)
    throw Error(c.path.string() + ": metadata '" + key + "' is " + quote(text, 40) + ", not a count");
  return v;
}

json metadata_json(const Checkpoint& c, const char* key) {
  try {
    return json::parse(metadata(c, key));
  } catch (const json::exception&) {  // a parse error, or a number past a double's range
    throw Error(c.path.string() + ": metadata '" + key + "' is not valid JSON");
  }
}

}  // namespace

void save_checkpoint(const std::filesystem::path& path, const TrainingState& state, const CheckpointInfo& info, bool finite_only) {
  const Layout l = layout(state, path.string());
  st::File f;
  for (const auto& [name, t] : l.floats) {
    std::vector<float> v = t->download();
    if (finite_only && !std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); }))
      throw Error(path.string() + ": not written: tensor '" + name + "' holds a non-finite value");
    f.tensors[name] = {t->shape(), std::move(v)};
  }
  for (const auto& [name, c] : l.counters) f.int64_tensors[name] = {{}, {c->value}};
  f.metadata = {{"step", std::to_string(info.step)},
                {"epoch", std::to_string(info.epoch)},
                {"config", to_json(info.config).dump()},
                {"trainer", info.trainer.dump()}};
  st::write(path, f);
}

Checkpoint load_checkpoint(const std::filesystem::path& path) {
  Checkpoint c;
  c.path = path;
  c.file = st::read(path, st::Int64s::Exact);
  c.info.step = metadata_int(c, "step");
  c.info.epoch = metadata_int(c, "epoch");
  c.info.config = from_json(metadata_json(c, "config"), path.string() + " (metadata 'config')");
  c.info.trainer = metadata_json(c, "trainer");
  return c;
}

void restore_checkpoint(const Checkpoint& ckpt, const TrainingState& state, const ModelConfig& running, bool part) {
  const std::string where = ckpt.path.string();
  const Layout l = layout(state, where);
  const auto& floats = ckpt.file.tensors;
  const auto& ints = ckpt.file.int64_tensors;

  json there = to_json(ckpt.info.config), here = to_json(running);
  there.erase("training"), here.erase("training");
  if (part) there.erase("mode"), here.erase("mode");
  if (there != here) {
    std::string msg = where + ": made for another model: " + first_difference(there, here, "");
    for (const auto& [name, t] : l.floats) {
      auto it = floats.find(name);
      if (it != floats.end() && it->second.shape != t->shape()) {
        msg += "; tensor '" + name + "' is " + shape_of(it->second.shape) + " there, " + shape_of(t->shape()) + " here";
        break;
      }
    }
    throw Error(msg);
  }

  // Everything is checked before anything is uploaded: a refused checkpoint changes nothing.
  for (const auto& [name, t] : l.floats) {
    auto it = floats.find(name);
    if (it == floats.end())
      throw Error(where + ": " + (ints.count(name) ? "tensor '" + name + "' is I64, not F32" : "no tensor '" + name + "'"));
    if (it->second.shape != t->shape())
      throw Error(where + ": tensor '" + name + "' is " + shape_of(it->second.shape) + ", not " + shape_of(t->shape()));
  }
  for (const auto& [name, c] : l.counters) {
    auto it = ints.find(name);
    if (it == ints.end())
      throw Error(where + ": " + (floats.count(name) ? "tensor '" + name + "' is F32, not I64" : "no tensor '" + name + "'"));
    if (!it->second.shape.empty()) throw Error(where + ": tensor '" + name + "' is " + shape_of(it->second.shape) + ", not a scalar");
  }
  // Without optimizer slots (inference) the optimizer's tensors are not wanted, nor unexpected.
  auto skipped = [&](const std::string& name) { return part || (state.optimizer.empty() && name.rfind("optimizer.", 0) == 0); };
  std::vector<std::string> extra;
  for (const auto& [name, t] : floats)
    if (!l.floats.count(name) && !skipped(name)) extra.push_back(name);
  for (const auto& [name, t] : ints)
    if (!l.counters.count(name) && !skipped(name)) extra.push_back(name);
  if (!extra.empty())
    throw Error(where + ": tensor " + quote(extra.front()) + " is not part of this model" +
                (extra.size() > 1 ? " (nor are " + std::to_string(extra.size() - 1) + " more)" : ""));

  for (const auto& [name, t] : l.floats) t->upload(floats.at(name).data);
  for (const auto& [name, c] : l.counters) c->value = ints.at(name).data.at(0);
}

}  // namespace nvs::model
