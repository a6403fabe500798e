#pragma once
// A layer made of named parts wired by hand (Decoder, Refiner, NvsHead: skips, two outputs,
// views between them): the parts' parameters collect as PREFIX + part prefix + key, and the
// training mode reaches every part. Sequential is the other container, for plain chains.
#include <string>
#include <utility>
#include <vector>

#include "trainer/model/layer.hpp"

namespace nvs::model {

class Composite : public Layer {
 public:
  void collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) override {
    for (auto& [name, part] : parts_) part->collect(prefix + name, params, buffers);
  }
  void collect_counters(const std::string& prefix, std::vector<Counter*>& counters) override {
    for (auto& [name, part] : parts_) part->collect_counters(prefix + name, counters);
  }
  void visit(const std::function<void(Layer&)>& f) override {
    for (const auto& part : parts_) part.second->visit(f);
  }
  void set_training(bool on) override {
    Layer::set_training(on);
    for (auto& part : parts_) part.second->set_training(on);
  }

 protected:
  // `prefix` is the part's state_dict prefix, "layer5." (or "" for a part whose own children
  // carry the names); the part must live as long as this layer.
  void add_part(std::string prefix, Layer& part) { parts_.emplace_back(std::move(prefix), &part); }

 private:
  std::vector<std::pair<std::string, Layer*>> parts_;
};

}  // namespace nvs::model
