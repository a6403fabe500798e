#pragma once
// Layers as modules on the kernels: each a forward/backward pair built for one input shape,
// whose output, input gradient, parameters, gradients and kernel plans are all allocated by
// its constructor, so that a training step records dispatches and allocates nothing.
//
// Parameters and buffers carry the names of the equivalent PyTorch module's state_dict keys
// ("0.weight", "1.running_mean"), so that checkpoints load in PyTorch and PyTorch weights load
// here by name.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/error.hpp"
#include "engine/recorder.hpp"
#include "engine/tensor.hpp"
#include "kernels/activation.hpp"

namespace nvs::model {

// Runs a kernel's plan for a layer: its errors, which already name the shapes, gain the layer's
// name and keep their kind (a Vulkan failure as it is, out of device memory as such).
template <class Make>
auto plan_for(const std::string& layer, Make&& make) -> decltype(make()) {
  try {
    return make();
  } catch (const VulkanError&) {
    throw;
  } catch (const OutOfDeviceMemory& e) {
    throw OutOfDeviceMemory(layer + ": " + e.what());
  } catch (const Error& e) {
    throw Error(layer + ": " + e.what());
  }
}

// How a parameter or buffer starts out (Pix2Vox's initialisation, DESIGN.md section 5).
struct Init {
  enum Kind { Zeros, Ones, KaimingNormal, Normal } kind = Zeros;
  float stddev = 0.0f;  // Normal
  int64_t fan_in = 0;   // KaimingNormal: std sqrt(2 / fan_in)
};

// A parameter (trainable, with a gradient) or a buffer (running statistics: no gradient).
struct Parameter {
  std::string name;  // the full state_dict key, set by collect()
  Tensor value;
  Tensor grad;  // same shape as value; undefined for buffers
  bool trainable = true;  // false: frozen; the optimizer leaves it alone
  Init init;
};

// A host-side integer of the state_dict: BatchNorm's num_batches_tracked, an int64 in
// PyTorch. It is counted on the host (one per training forward recorded) rather than kept in
// an fp32 device buffer, which would round it past 2^24 and give the checkpoint the wrong dtype.
struct Counter {
  std::string name;  // the full state_dict key, set by collect_counters()
  int64_t value = 0;
};

class Layer {
 public:
  virtual ~Layer() = default;
  Layer() = default;
  Layer(const Layer&) = delete;  // parameters and plans belong to one layer
  Layer& operator=(const Layer&) = delete;

  virtual const Shape& output_shape() const = 0;
  // What PyTorch would print for it, for messages: "Conv3d(4, 8, k3 s1 p1 d1)".
  virtual std::string describe() const = 0;

  // Records the forward pass of x (which must have the shape the layer was built for; the
  // handle is kept for the backward) and returns the layer's own output tensor.
  virtual const Tensor& forward(Recorder& rec, const Tensor& x) = 0;
  // gy = dL/d(output) of the last forward. Adds dL/dparam into each parameter's grad (the
  // trainer zeroes grads once per step, so two forward/backward pairs in one step add up) and
  // returns dL/dx in the layer's own tensor, or an undefined tensor when the layer was built
  // without an input gradient (the first layer on images).
  virtual const Tensor& backward(Recorder& rec, const Tensor& gy) = 0;

  // Appends parameters and buffers named prefix + "weight" etc.
  virtual void collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) {
    (void)prefix, (void)params, (void)buffers;
  }
  virtual void collect_counters(const std::string& prefix, std::vector<Counter*>& counters) { (void)prefix, (void)counters; }

  // How many entries of a PyTorch nn.Sequential this layer stands for: a batch norm with a
  // fused activation is nn.BatchNorm followed by the activation module, two indices.
  virtual int module_count() const { return 1; }

  // Calls f on this layer or, for a container, on every layer inside it that is not a container
  // itself, in build order: what a model is made of, for benchmarks of its exact shapes.
  virtual void visit(const std::function<void(Layer&)>& f) { f(*this); }

  // Training or eval mode (batch norm's statistics); containers pass it to their children.
  virtual void set_training(bool on) { training_ = on; }
  bool training() const { return training_; }

 protected:
  bool training_ = true;
};

// Throws nvs::Error "<layer> <pass>: <what> is AxB, expected CxD" unless t has the shape.
void check_shape(const Layer& layer, const char* pass, const char* what, const Tensor& t, const Shape& want);
// A trainable parameter with its gradient, or a buffer (no gradient, not trainable).
Parameter make_parameter(Context& ctx, const Shape& shape, Init init);
Parameter make_buffer(Context& ctx, const Shape& shape, Init init);
// Appends `weight` and, when it exists, `bias` as PREFIXweight / PREFIXbias (conv, linear).
void collect_weight_and_bias(const std::string& prefix, Parameter& weight, Parameter& bias, std::vector<Parameter*>& params);
// Whether a weight pass is needed: frozen weights (a pretrained trunk's first layers) skip it.
inline bool needs_weight_pass(const Parameter& weight, const Parameter& bias) {
  return weight.trainable || (bias.value.defined() && bias.trainable);
}
// "leaky_relu(0.2)", "relu", for describe().
std::string act_string(kernels::Act act, float param);

}  // namespace nvs::model
