#pragma once
// Batch normalisation over N x C x S tensors (BatchNorm2d / BatchNorm3d), PyTorch's semantics:
// training mode normalises with the batch mean and biased variance and moves the running
// estimates by momentum (unbiased variance); eval mode uses the running estimates. An
// activation after it is fused into the same pass (DESIGN.md section 4). Planned once per
// shape: the per-channel statistics live in the object, so the backward uses the forward's.
//
// Training mode takes one of two plans (BnPlan):
// - Split: the per-channel sums over the whole tensor (channel_reduce.comp), the coefficients
//   (batchnorm_stats.comp), then the apply pass over every texel at once: three dispatches,
//   each as wide as the tensor. For GPUs.
// - PerChannel: one dispatch, a workgroup per channel that sums its statistics, makes its
//   coefficients and applies them, its second read of the channel mostly from cache. For CPU
//   devices, where a few workgroups a core are enough and the data read twice stays near the
//   core (bench/RESULTS.md: 22-41% off each pass on lavapipe); a GPU would run only C
//   workgroups.
// Auto takes PerChannel on CPU devices. Eval mode is always split (no sums to make).
#include <vector>

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"
#include "kernels/activation.hpp"

namespace nvs::kernels {

enum class BnPlan { Auto, Split, PerChannel };

class BatchNorm {
 public:
  BatchNorm(Context& ctx, const Shape& input, Act act = Act::Identity, float act_param = 0.0f, float eps = 1e-5f,
            float momentum = 0.1f, BnPlan plan = BnPlan::Auto);
  const Shape& shape() const { return shape_; }
  int64_t channels() const { return shape_[1]; }

  // y = act(gamma (x - mean) / sqrt(var + eps) + beta); training updates running_*.
  void forward(Recorder& rec, const Tensor& x, const Tensor& gamma, const Tensor& beta, const Tensor& running_mean,
               const Tensor& running_var, const Tensor& y, bool training);
  // gx, dgamma, dbeta from gy at the activation's output y; the last forward's mode and
  // statistics. dgamma / dbeta are added to when accumulate.
  void backward(Recorder& rec, const Tensor& x, const Tensor& y, const Tensor& gy, const Tensor& gx, const Tensor& dgamma,
                const Tensor& dbeta, bool accumulate = false);

 private:
  // shaders/batchnorm.glsl's seven bindings (st, gamma, beta, running mean and variance,
  // dgamma, dbeta) and its BnBindings (their element offsets).
  struct Bindings {
    int32_t channels, st, gamma, beta, rmean, rvar, dgamma, dbeta;
  };
  struct Coefficients {
    std::vector<Arg> args;
    Bindings offsets;
  };
  void check(const char* pass, const char* what, const Tensor& t, const Shape& want) const;
  // The running statistics are written when `training`.
  Coefficients coefficients(const Tensor& gamma, const Tensor& beta, const Tensor& rm, const Tensor& rv, const Tensor& dgamma,
                            const Tensor& dbeta, bool training) const;
  // y = act(x scale + shift), or gx from g, the gradient at the activation's output y (read
  // only backward with an activation); with the per-channel plan in training mode the sums and
  // coefficients first.
  void apply(Recorder& rec, bool backward, const Tensor& x, const Tensor& g, const Tensor& out, const Tensor& y, const Coefficients& k,
             float accumulate) const;
  // batchnorm_stats.comp's MODE.
  void stats(Recorder& rec, int mode, const Coefficients& k, float accumulate);
  Shape shape_;
  Act act_;
  float act_param_, eps_, momentum_;
  bool trained_ = true;   // mode of the last forward
  bool per_channel_;      // the plan
  Tensor stats_;          // mean, var, invstd, scale, shift, s0, s1: C each
};

}  // namespace nvs::kernels
