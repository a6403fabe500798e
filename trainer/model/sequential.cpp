#include "sequential.hpp"

#include "engine/error.hpp"

namespace nvs::model {

void Sequential::append(std::string name, std::unique_ptr<Layer> layer) {
  for (const auto& [n, l] : children_)
    if (n == name) throw Error("Sequential: two children named '" + name + "' (" + l->describe() + ", " + layer->describe() + ")");
  layer->set_training(training_);
  // An explicit name takes no index; a numbered child moves the next index past itself.
  if (name == std::to_string(next_index_)) next_index_ += layer->module_count();
  children_.emplace_back(std::move(name), std::move(layer));
}

std::string Sequential::describe() const {
  std::string s = "Sequential(";
  for (size_t i = 0; i < children_.size(); ++i) s += (i ? ", " : "") + children_[i].first + ": " + children_[i].second->describe();
  return s + ")";
}

const Tensor& Sequential::forward(Recorder& rec, const Tensor& x) {
  if (children_.empty()) throw Error("Sequential on " + shape_string(input_) + " forward: no layers");
  const Tensor* h = &x;
  for (auto& [name, layer] : children_) h = &layer->forward(rec, *h);
  return *h;
}

const Tensor& Sequential::backward(Recorder& rec, const Tensor& gy) {
  if (children_.empty()) throw Error("Sequential on " + shape_string(input_) + " backward: no layers");
  const Tensor* g = &gy;
  for (size_t i = children_.size(); i-- > 0;) {
    g = &children_[i].second->backward(rec, *g);
    if (i > 0 && !g->defined())
      throw Error("Sequential backward: child '" + children_[i].first + "' (" + children_[i].second->describe() +
                  ") was built without an input gradient, but child '" + children_[i - 1].first + "' needs one");
  }
  return *g;
}

void Sequential::collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) {
  for (auto& [name, layer] : children_) layer->collect(prefix + name + ".", params, buffers);
}

void Sequential::collect_counters(const std::string& prefix, std::vector<Counter*>& counters) {
  for (auto& [name, layer] : children_) layer->collect_counters(prefix + name + ".", counters);
}

void Sequential::visit(const std::function<void(Layer&)>& f) {
  for (const auto& [name, layer] : children_) layer->visit(f);
}

void Sequential::set_training(bool on) {
  Layer::set_training(on);
  for (auto& [name, layer] : children_) layer->set_training(on);
}

}  // namespace nvs::model
