#include "loss.hpp"

#include <algorithm>

#include "dispatch.hpp"

namespace nvs::kernels {

namespace {

struct BcePush {
  int32_t B, N, chunk, chunks;
  float eps, inv_count;
  int32_t v_off, p_off, t_off, dv_off, part_off, loss_off, dp_off;
};

constexpr uint32_t kLocal = 64;
constexpr int64_t kChunk = kLocal * 8;  // voxels (or vec4s) per workgroup: 8 per lane

// Chunks of kChunk per sample of `n` voxels, in vec4s when `v4`.
int64_t bce_chunks(int64_t n, bool v4) { return (n / (v4 ? 4 : 1) + kChunk - 1) / kChunk; }

// Both modes of weighted_bce.comp: the chunks' partial sums (and dV), then the loss and dp.
// An undefined dV or dp is not computed (p is not read without `weighted`).
void bce_passes(Recorder& rec, bool weighted, int64_t B, int64_t K, int64_t N, float eps, const Tensor& V, const Tensor& p,
                const Tensor& t, const Tensor& part, const Tensor& loss, const Tensor& dV, const Tensor& dp) {
  Context& ctx = rec.context();
  const bool want_dv = dV.defined(), want_dp = weighted && dp.defined();
  AlignedArg gv = aligned_arg(V, Access::Read), gp = aligned_arg(weighted ? p : V, Access::Read), gt = aligned_arg(t, Access::Read);
  AlignedArg gd = aligned_arg(want_dv ? dV : part, want_dv ? Access::Write : Access::Read);
  AlignedArg gpart = aligned_arg(part, Access::ReadWrite), gl = aligned_arg(loss, Access::Write);
  AlignedArg gdp = aligned_arg(want_dp ? dp : loss, Access::Write);
  AlignedArg tv = texel_arg(V), tt = texel_arg(t);
  // N a multiple of 4: every sample starts on a vec4 too.
  const bool v4 = vec4_fits(N, {tv, tt}) && (!want_dv || gd.offset % 4 == 0);
  const int32_t w = v4 ? 4 : 1;
  if (v4) gv.offset = tv.offset, gt.offset = tt.offset;  // the VEC4 path reads the texel views
  const int64_t chunks = bce_chunks(N, v4);
  // Two vec4s a lane at each step (weighted_bce.comp's R) where a lane stores dV for several
  // views and N and dV's offset allow: the pairs of stores pay there; plain BCE's passes, which
  // store one vec4 a step or none, were slower with them (bench/RESULTS.md, 2026-12-21).
  const int64_t r = v4 && want_dv && K > 1 && N / 4 % 2 == 0 && gd.offset / 4 % 2 == 0 ? 2 : 1;
  BcePush push{int32_t(B), int32_t(N / w), int32_t(kChunk), int32_t(chunks), eps, float(1.0 / double(B * N)),
               int32_t(gv.offset / w), int32_t(gp.offset), int32_t(gt.offset / w), int32_t(gd.offset / w), int32_t(gpart.offset), int32_t(gl.offset), int32_t(gdp.offset)};
  const std::string name = std::string(weighted ? "weighted_bce_k" + std::to_string(K) : "bce") + (want_dv ? "_dv" : "") +
                           (want_dp ? "_dp" : "") + (v4 ? "_vec4" : "") + "_r" + std::to_string(r);
  std::vector<BindingKind> kinds(7, BindingKind::Storage);
  kinds.insert(kinds.end(), 2, BindingKind::Texel);
  const std::vector<Arg> args{gv.arg, gp.arg, gt.arg, gd.arg, gpart.arg, gl.arg, gdp.arg, tv.arg, tt.arg};
  auto spec = [&](uint32_t mode) {
    return std::vector<uint32_t>{kLocal, mode, weighted ? 1u : 0u, uint32_t(K), want_dv ? 1u : 0u, want_dp ? 1u : 0u, v4 ? 1u : 0u, uint32_t(r)};
  };
  rec.dispatch(pipeline(ctx, "weighted_bce", name + "_chunks", kinds, spec(0), sizeof push), args, &push, sizeof push,
               uint32_t(chunks), uint32_t(B));
  rec.dispatch(pipeline(ctx, "weighted_bce", name + "_finish", kinds, spec(1), sizeof push), args, &push, sizeof push,
               uint32_t((B * K + 1 + kLocal - 1) / kLocal), 1);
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
  // Sized for the scalar path, which has the most chunks.
  part_ = Tensor::empty(ctx, {B_ * bce_chunks(N_, false) * (1 + K_)});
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
  bce_passes(rec, true, B_, K_, N_, eps_, V, p, t, part_, loss, dV, dp);
}

void bce(Recorder& rec, const Tensor& r, const Tensor& t, const Tensor& loss, const Tensor& dr, float eps) {
  if (!r.defined() || !t.defined()) fail("bce", "undefined tensor");
  need("bce", "t", t, r.shape());
  need("bce", "loss", loss, {1});
  if (dr.defined()) need("bce", "dr", dr, r.shape());
  const int64_t n = r.numel();
  Tensor part = Tensor::empty(rec.context(), {bce_chunks(n, false) * 2});
  bce_passes(rec, false, 1, 1, n, eps, r, r, t, part, loss, dr, Tensor());
}

void iou_counts(Recorder& rec, const Tensor& pred, const Tensor& target, const std::vector<float>& thresholds, const Tensor& counts) {
  if (!pred.defined() || !target.defined() || !counts.defined()) fail("iou", "undefined tensor");
  if (pred.shape() != target.shape()) fail("iou", "pred " + shape_string(pred.shape()) + " and target " + shape_string(target.shape()) + " differ");
  if (thresholds.empty() || thresholds.size() > 8) fail("iou", "needs 1 to 8 thresholds, got " + std::to_string(thresholds.size()));
  const int64_t B = pred.size(0), N = pred.numel() / B, T = int64_t(thresholds.size());
  need("iou", "counts", counts, {B, 2, T});
  Context& ctx = rec.context();
  AlignedArg gp = aligned_arg(pred, Access::Read), gt = aligned_arg(target, Access::Read), gc = aligned_arg(counts, Access::Write);
  AlignedArg tp = texel_arg(pred), tt = texel_arg(target);
  const bool v4 = vec4_fits(N, {tp, tt});  // N a multiple of 4: every sample starts on a vec4 too
  const int32_t w = v4 ? 4 : 1;
  if (v4) gp.offset = tp.offset, gt.offset = tt.offset;  // the VEC4 path reads the texel views
  struct {
    int32_t N, pred_off, target_off, counts_off;
    float th[8];
  } p{int32_t(N) / w, int32_t(gp.offset) / w, int32_t(gt.offset) / w, int32_t(gc.offset), {}};
  std::copy(thresholds.begin(), thresholds.end(), p.th);
  constexpr uint32_t kLocal = 64;
  rec.dispatch(pipeline(ctx, "iou", "iou_t" + std::to_string(T) + (v4 ? "_vec4" : ""),
                        {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::Texel, BindingKind::Texel},
                        {kLocal, uint32_t(T), v4 ? 1u : 0u}, sizeof p),
               {gp.arg, gt.arg, gc.arg, tp.arg, tt.arg}, p, uint32_t(B));
}

}  // namespace nvs::kernels
