#pragma once
// Adam and SGD with momentum (torch.optim semantics), one fused pass per parameter buffer,
// optional L2 weight decay and clipping by the global gradient norm (computed on the device
// over all buffers, as torch.nn.utils.clip_grad_norm_).
#include <vector>

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

namespace nvs::kernels {

struct OptimizerConfig {
  enum Kind { Adam, Sgd } kind = Adam;
  float lr = 1e-4f;
  float beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f;  // Adam; SGD's momentum is beta1
  float weight_decay = 0.0f;
  float max_grad_norm = 0.0f;  // <= 0: no clipping
};

struct ParamSlot {
  Tensor param, grad, m, v;  // m: first moment / momentum; v: second moment (Adam)
  float lr_scale = 1.0f;     // this buffer's learning rate is lr x lr_scale (a torch param group's)
};

class Optimizer {
 public:
  // Makes the state (zeros) for each (param, grad) pair.
  Optimizer(Context& ctx, OptimizerConfig cfg, std::vector<std::pair<Tensor, Tensor>> params);
  // One step over all buffers; `step` counts from 1 (bias correction, SGD's first step).
  void step(Recorder& rec, int64_t step);
  // The sum of squares of all gradients the last step saw (one value; its root is the global
  // norm clipping compares): a trainer reads it to log the norm and to stop on a non-finite one.
  const Tensor& grad_sumsq() const { return sumsq_; }
  const OptimizerConfig& config() const { return cfg_; }
  std::vector<ParamSlot>& slots() { return slots_; }

 private:
  OptimizerConfig cfg_;
  std::vector<ParamSlot> slots_;
  Tensor sumsq_parts_, sumsq_, scratch_;
};

}  // namespace nvs::kernels
