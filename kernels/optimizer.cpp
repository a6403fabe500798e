#include "optimizer.hpp"

#include <cmath>

#include "dispatch.hpp"
#include "elementwise.hpp"

namespace nvs::kernels {

Optimizer::Optimizer(Context& ctx, OptimizerConfig cfg, std::vector<std::pair<Tensor, Tensor>> params) : cfg_(cfg) {
  if (params.empty()) fail("optimizer", "no parameters");
  if (!(cfg.lr > 0)) fail("optimizer", "learning rate must be positive");
  for (auto& [p, g] : params) {
    if (!p.defined() || !g.defined()) fail("optimizer", "undefined parameter or gradient");
    if (p.shape() != g.shape()) fail("optimizer", "parameter " + shape_string(p.shape()) + " and gradient " + shape_string(g.shape()) + " differ");
    ParamSlot s{p, g, Tensor::empty(ctx, p.shape()), cfg.kind == OptimizerConfig::Adam ? Tensor::empty(ctx, p.shape()) : Tensor()};
    slots_.push_back(s);
  }
  Recorder rec(ctx);
  for (ParamSlot& s : slots_) {
    fill(rec, s.m, 0.0f);
    if (s.v.defined()) fill(rec, s.v, 0.0f);
  }
  sumsq_ = Tensor::empty(ctx, {1});
  fill(rec, sumsq_, 0.0f);
  rec.run();
  int64_t biggest = int64_t(slots_.size());
  for (auto& s : slots_) biggest = std::max(biggest, s.grad.numel());
  sumsq_parts_ = Tensor::empty(ctx, {int64_t(slots_.size())});
  scratch_ = Tensor::empty(ctx, {std::max<int64_t>(1, sum_scratch_size(biggest))});
}

void Optimizer::step(Recorder& rec, int64_t step) {
  if (step < 1) fail("optimizer", "steps count from 1");
  Context& ctx = rec.context();
  // Sum of squares per buffer (fixed order), then over buffers: for clipping, and grad_sumsq().
  for (size_t i = 0; i < slots_.size(); ++i)
    sum_of_squares(rec, slots_[i].grad.reshape({-1}), sumsq_parts_.slice(int64_t(i), int64_t(i) + 1), scratch_);
  sum(rec, sumsq_parts_, sumsq_, scratch_);
  const bool adam = cfg_.kind == OptimizerConfig::Adam;
  const double bc1 = adam ? 1.0 - std::pow(double(cfg_.beta1), double(step)) : 1.0;
  const double bc2 = adam ? 1.0 - std::pow(double(cfg_.beta2), double(step)) : 1.0;
  for (ParamSlot& s : slots_) {
    AlignedArg w = aligned_arg(s.param, Access::ReadWrite), g = aligned_arg(s.grad, Access::Read);
    AlignedArg m = aligned_arg(s.m, Access::ReadWrite), v = aligned_arg(adam ? s.v : s.m, Access::ReadWrite);
    AlignedArg q = aligned_arg(sumsq_, Access::Read);
    const bool v4 = vec4_fits(s.param.numel(), {w, g, m, v});
    const int32_t e = v4 ? 4 : 1;  // elements per invocation
    struct {
      int32_t n;
      float lr, b1, b2, eps, wd, bc1, bc2_sqrt, max_norm;
      int32_t first;
      int32_t w_off, g_off, m_off, v_off, sumsq_off;
    } p{int32_t(s.param.numel()) / e, cfg_.lr * s.lr_scale, cfg_.beta1, cfg_.beta2, cfg_.eps, cfg_.weight_decay, float(bc1),
        float(std::sqrt(bc2)), cfg_.max_grad_norm, step == 1 ? 1 : 0, int32_t(w.offset) / e, int32_t(g.offset) / e,
        int32_t(m.offset) / e, int32_t(v.offset) / e, int32_t(q.offset)};
    constexpr uint32_t kLocal = 256;
    auto grid = grid_1d(ctx, uint64_t(p.n), kLocal);
    rec.dispatch(pipeline(ctx, "optimizer", std::string(adam ? "adam" : "sgd") + (v4 ? "_vec4" : ""),
                          std::vector<BindingKind>(5, BindingKind::Storage), {kLocal, adam ? 1u : 0u, v4 ? 1u : 0u}, sizeof p),
                 {w.arg, g.arg, m.arg, v.arg, q.arg}, p, grid.x, grid.y);
  }
}

}  // namespace nvs::kernels
