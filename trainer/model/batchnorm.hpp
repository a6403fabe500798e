#pragma once
// nn.BatchNorm2d / nn.BatchNorm3d (affine, running statistics, momentum 0.1, eps 1e-5) with
// an optional fused activation after it (ReLU, LeakyReLU, ELU): one pass over the data
// instead of two, and in a Sequential it stands for both PyTorch modules (module_count 2), so
// the state_dict indices stay PyTorch's. Weight 1, bias 0, running mean 0, running var 1.
#include <optional>

#include "kernels/batchnorm.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::model {

class BatchNorm : public Layer {
 public:
  // act_param: LeakyReLU's slope or ELU's alpha, by default DESIGN.md's (0.2, 1).
  BatchNorm(Context& ctx, const Shape& input, kernels::Act act = kernels::Act::Identity,
            std::optional<float> act_param = std::nullopt, float eps = 1e-5f, float momentum = 0.1f);

  const Shape& output_shape() const override { return bn_.shape(); }
  std::string describe() const override;
  const Tensor& forward(Recorder& rec, const Tensor& x) override;
  const Tensor& backward(Recorder& rec, const Tensor& gy) override;
  void collect(const std::string& prefix, std::vector<Parameter*>& params, std::vector<Parameter*>& buffers) override;
  // num_batches_tracked: PyTorch counts the training forwards; so does this, on the host, at
  // record time. (With a fixed momentum PyTorch never reads it; it is state_dict state only.)
  void collect_counters(const std::string& prefix, std::vector<Counter*>& counters) override;
  int module_count() const override { return act_ == kernels::Act::Identity ? 1 : 2; }

  const kernels::BatchNorm& kernel() const { return bn_; }
  kernels::Act act() const { return act_; }
  Parameter& weight() { return weight_; }
  Parameter& bias() { return bias_; }
  Parameter& running_mean() { return running_mean_; }
  Parameter& running_var() { return running_var_; }
  Counter& num_batches_tracked() { return batches_; }

 private:
  kernels::Act act_;
  float act_param_;
  kernels::BatchNorm bn_;
  Parameter weight_, bias_, running_mean_, running_var_;
  Counter batches_;
  Tensor y_, gx_, x_;
};

}  // namespace nvs::model
