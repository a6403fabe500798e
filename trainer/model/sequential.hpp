#pragma once
// nn.Sequential: children run in order, forward and (reversed) backward. Each child is built
// by add() for the shape the previous one gives, and named as PyTorch numbers them: "0", "1",
// ..., a child advancing the index by its module_count() (a batch norm with a fused
// activation takes two), or by an explicit name. Parameters collect as "<name>.<key>".
#include <memory>
#include <utility>

#include "trainer/model/layer.hpp"

namespace nvs::model {

class Sequential : public Layer {
 public:
  Sequential(Context& ctx, Shape input) : ctx_(ctx), input_(std::move(input)) {}

  // Builds L(ctx, <current output shape>, args...) as the next child, named by its index.
  template <class L, class... Args>
  L& add(Args&&... args) {
    return add_named<L>(std::to_string(next_index_), std::forward<Args>(args)...);
  }
  template <class L, class... Args>
  L& add_named(std::string name, Args&&... args) {
    auto layer = std::make_unique<L>(ctx_, output_shape(), std::forward<Args>(args)...);
    L& ref = *layer;
    append(std::move(name), std::move(layer));
    return ref;
  }

  const Shape& input_shape() const { return input_; }
  const Shape& output_shape() const override { return children_.empty() ? input_ : children_.back().second->output_shape(); }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  void collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) override;
  void collect_counters(const std::string& prefix, std::vector<Counter*>& counters) override;
  void visit(const std::function<void(Layer&)>& f) override;
  void set_training(bool on) override;

  size_t size() const { return children_.size(); }
  Layer& operator[](size_t i) { return *children_.at(i).second; }
  const std::string& name(size_t i) const { return children_.at(i).first; }

 private:
  void append(std::string name, std::unique_ptr<Layer> layer);
  Context& ctx_;
  Shape input_;
  std::vector<std::pair<std::string, std::unique_ptr<Layer>>> children_;
  int next_index_ = 0;
};

}  // namespace nvs::model
