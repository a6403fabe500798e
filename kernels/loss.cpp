#include "loss.hpp"

#include <algorithm>

#include "dispatch.hpp"
#include "elementwise.hpp"

namespace nvs::kernels {

namespace {

struct BcePush {
  FastDivisor div_N, div_K;  // first: a uvec2 is 8-byte aligned in the shader's block
  int32_t B, K, N;
  float eps;
  int32_t v_off, p_off, t_off, dr_off, o_off;
};

// One mode of weighted_bce.comp.
void bce_pass(Recorder& rec, int mode, bool weighted, const BcePush& base, const Tensor& V, const Tensor& p, const Tensor& t,
              const Tensor& dr, const Tensor& out, uint32_t groups_x, uint32_t groups_y) {
  Context& ctx = rec.context();
  AlignedArg gv = aligned_arg(V, Access::Read), gp = aligned_arg(p, Access::Read), gt = aligned_arg(t, Access::Read);
  AlignedArg gd = aligned_arg(dr, mode == 0 ? Access::Write : Access::Read), go = aligned_arg(out, Access::Write);
  BcePush push = base;
  push.v_off = int32_t(gv.offset), push.p_off = int32_t(gp.offset), push.t_off = int32_t(gt.offset);
  push.dr_off = int32_t(gd.offset), push.o_off = int32_t(go.offset);
  constexpr uint32_t kLocal = 256;
  static const char* names[2][3] = {{"bce", "", ""}, {"weighted_bce_loss", "weighted_bce_dv", "weighted_bce_dp"}};
  auto& pl = pipeline(ctx, "weighted_bce", names[weighted][mode], std::vector<BindingKind>(5, BindingKind::Storage),
                      {kLocal, uint32_t(mode), weighted ? 1u : 0u}, sizeof push);
  rec.dispatch(pl, {gv.arg, gp.arg, gt.arg, gd.arg, go.arg}, push, groups_x, groups_y);
}

void need(const char* op, const char* what, const Tensor& t, const Shape& want) {
  if (!t.defined()) fail(op, std::string(what) + " is undefined");
  if (t.numel() != shape_numel(want) || (t.dims() > 1 && t.shape() != want))
    fail(op, std::string(what) + " is " + shape_string(t.shape()) + ", expected " + shape_string(want));
}

}  // namespace

WeightedBce::WeightedBce(Context& ctx, int64_t batch, int64_t views, int64_t voxels, float eps)
    : B_(batch), K_(views), N_(voxels), eps_(eps) {
  if (batch < 1 || views < 1 || voxels < 1)
    fail("weighted_bce", "zero-sized problem: " + std::to_string(batch) + " x " + std::to_string(views) + " x " + std::to_string(voxels));
  if (!(eps > 0 && eps < 0.5f)) fail("weighted_bce", "eps must be in (0, 0.5)");
  dr_ = Tensor::empty(ctx, {B_ * N_});
  terms_ = Tensor::empty(ctx, {B_ * N_});
  const int64_t s = sum_scratch_size(B_ * N_);
  if (s > 0) scratch_ = Tensor::empty(ctx, {s});
}

void WeightedBce::forward_backward(Recorder& rec, const Tensor& V, const Tensor& p, const Tensor& t, const Tensor& loss,
                                   const Tensor& dV, const Tensor& dp) const {
  const char* op = "weighted_bce";
  need(op, "V", V, {B_, K_, N_});
  need(op, "p", p, {B_, K_});
  need(op, "t", t, {B_, N_});
  need(op, "loss", loss, {1});
  if (dV.defined()) need(op, "dV", dV, {B_, K_, N_});
  if (dp.defined()) need(op, "dp", dp, {B_, K_});
  Context& ctx = rec.context();
  const BcePush base{fast_divisor(uint32_t(N_)), fast_divisor(uint32_t(K_)), int32_t(B_), int32_t(K_), int32_t(N_), eps_, 0, 0, 0, 0, 0};
  auto g0 = grid_1d(ctx, uint64_t(B_ * N_), 256);
  bce_pass(rec, 0, true, base, V, p, t, dr_, terms_, g0.x, g0.y);
  sum(rec, terms_, loss, scratch_);
  if (dV.defined()) {
    auto g1 = grid_1d(ctx, uint64_t(B_ * K_ * N_), 256);
    bce_pass(rec, 1, true, base, V, p, t, dr_, dV, g1.x, g1.y);
  }
  if (dp.defined()) bce_pass(rec, 2, true, base, V, p, t, dr_, dp, uint32_t(B_ * K_), 1);
}

void bce(Recorder& rec, const Tensor& r, const Tensor& t, const Tensor& loss, const Tensor& dr, float eps) {
  if (!r.defined() || !t.defined()) fail("bce", "undefined tensor");
  need("bce", "t", t, r.shape());
  need("bce", "loss", loss, {1});
  if (dr.defined()) need("bce", "dr", dr, r.shape());
  Context& ctx = rec.context();
  const int64_t n = r.numel();
  Tensor terms = Tensor::empty(ctx, {n});
  Tensor grad = dr.defined() ? dr : Tensor::empty(ctx, {n});
  const BcePush base{fast_divisor(uint32_t(n)), fast_divisor(1), 1, 1, int32_t(n), eps, 0, 0, 0, 0, 0};
  auto g0 = grid_1d(ctx, uint64_t(n), 256);
  bce_pass(rec, 0, false, base, r, r, t, grad, terms, g0.x, g0.y);
  sum(rec, terms, loss);
}

void iou_counts(Recorder& rec, const Tensor& pred, const Tensor& target, const std::vector<float>& thresholds, const Tensor& counts) {
  if (!pred.defined() || !target.defined() || !counts.defined()) fail("iou", "undefined tensor");
  if (pred.shape() != target.shape()) fail("iou", "pred " + shape_string(pred.shape()) + " and target " + shape_string(target.shape()) + " differ");
  if (thresholds.empty() || thresholds.size() > 8) fail("iou", "needs 1 to 8 thresholds, got " + std::to_string(thresholds.size()));
  const int64_t B = pred.size(0), N = pred.numel() / B, T = int64_t(thresholds.size());
  need("iou", "counts", counts, {B, 2, T});
  Context& ctx = rec.context();
  AlignedArg gp = aligned_arg(pred, Access::Read), gt = aligned_arg(target, Access::Read), gc = aligned_arg(counts, Access::Write);
  const bool v4 = vec4_fits(N, {gp, gt});  // N a multiple of 4: every sample starts on a vec4 too
  const int32_t w = v4 ? 4 : 1;
  struct {
    int32_t N, pred_off, target_off, counts_off;
    float th[8];
  } p{int32_t(N) / w, int32_t(gp.offset) / w, int32_t(gt.offset) / w, int32_t(gc.offset), {}};
  std::copy(thresholds.begin(), thresholds.end(), p.th);
  constexpr uint32_t kLocal = 64;
  rec.dispatch(pipeline(ctx, "iou", "iou_t" + std::to_string(T) + (v4 ? "_vec4" : ""), {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage},
                        {kLocal, uint32_t(T), v4 ? 1u : 0u}, sizeof p),
               {gp.arg, gt.arg, gc.arg}, p, uint32_t(B));
}

}  // namespace nvs::kernels
