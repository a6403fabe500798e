// The bandwidth-bound kernels against their CPU references on random shapes: odd sizes, batch
// 1 and batches larger than a workgroup, every mode.
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

#include "engine/error.hpp"
#include "kernels/activation.hpp"
#include "kernels/batchnorm.hpp"
#include "kernels/dispatch.hpp"
#include "kernels/linear.hpp"
#include "kernels/loss.hpp"
#include "kernels/optimizer.hpp"
#include "kernels/pool.hpp"
#include "kernels/random.hpp"
#include "kernels/reference.hpp"
#include "kernels/softmax.hpp"
#include "support.hpp"

using namespace nvs;
using namespace nvs::kernels;

namespace {

// y = act(x) and gx = gy act'(.) on the CPU, from y (from x for Clamp01) as the kernels do.
void reference_activation(Act a, float param, const std::vector<float>& x, const std::vector<float>& gy, std::vector<float>& y,
                          std::vector<float>& gx) {
  y.resize(x.size()), gx.resize(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    y[i] = ref::act(int(a), x[i], param);
    gx[i] = gy[i] * ref::act_grad(int(a), a == Act::Clamp01 ? x[i] : y[i], param);
  }
}

}  // namespace

TEST_CASE("Activations forward and backward match the reference", "[kernels][ops]") {
  Context& ctx = test::context();
  for (Act a : {Act::Relu, Act::LeakyRelu, Act::Elu, Act::Sigmoid, Act::Clamp01, Act::Identity})
    for (int64_t n : {1, 7, 1000, 70001}) {
      auto x = test::random_values(size_t(n), uint32_t(n), -2, 2), gy = test::random_values(size_t(n), 3);
      const float param = act_default_param(a);
      Tensor X = Tensor::from(ctx, {n}, x), GY = Tensor::from(ctx, {n}, gy), Y = Tensor::empty(ctx, {n}), GX = Tensor::empty(ctx, {n});
      Recorder rec(ctx);
      activation_forward(rec, a, X, Y, param);
      activation_backward(rec, a, a == Act::Clamp01 ? X : Y, GY, GX, param);
      rec.run();
      std::vector<float> y, gx;
      reference_activation(a, param, x, gy, y, gx);
      INFO(act_name(a) << " n=" << n);
      CHECK(test::max_scaled_error(Y.download(), y) < 1e-6);
      CHECK(test::max_scaled_error(GX.download(), gx) < 1e-6);
    }
}

TEST_CASE("Batch norm in training and eval mode, with fused activations, in both plans, matches the reference", "[kernels][ops]") {
  Context& ctx = test::context();
  struct Case {
    Shape shape;
    Act act;
    float mean = 0;  // added to the inputs: the one-pass statistics must not lose the variance
    // Each tensor lies in one with a sample more, after it (the vec4 paths must mask the texels
    // it shares with the last plane when C x S is odd: the inputs' extra sample holds NaNs, the
    // outputs' a sentinel that must stay) or, with `offset`, before it (with C x S odd the
    // tensors then start off a vec4 and the kernels take their scalar paths).
    bool offset = false;
  };
  for (const Case& c : {Case{{4, 3, 5, 5}, Act::Identity}, Case{{1, 5, 3, 4, 5}, Act::LeakyRelu}, Case{{9, 2, 7, 7}, Act::Elu},
                        Case{{3, 16, 8, 8, 8}, Act::Relu}, Case{{2, 3, 6, 6}, Act::Identity, 30.0f},
                        Case{{4, 3, 5, 5}, Act::Elu, 0.0f, true}})
    for (bool training : {true, false})
    for (BnPlan plan : {BnPlan::Split, BnPlan::PerChannel}) {
      const int64_t N = c.shape[0], C = c.shape[1], S = shape_numel(c.shape) / (N * C);
      const float param = act_default_param(c.act);
      auto x = test::random_values(size_t(shape_numel(c.shape)), 1, -2 + c.mean, 3 + c.mean), gy = test::random_values(x.size(), 2);
      auto gamma = test::random_values(size_t(C), 3, 0.5, 1.5), beta = test::random_values(size_t(C), 4);
      auto rm = test::random_values(size_t(C), 5), rv = test::random_values(size_t(C), 6, 0.5, 2);
      BatchNorm bn(ctx, c.shape, c.act, param, 1e-5f, 0.1f, plan);
      Shape outer = c.shape;
      outer[0] += 1;
      const int64_t lead = c.offset ? 1 : 0;
      auto inside = [&](const Tensor& t) { return t.slice(lead, lead + N); };
      const float nan = std::numeric_limits<float>::quiet_NaN(), sentinel = 1234.5f;
      auto place = [&](const std::vector<float>& v, float fill) {
        std::vector<float> padded(size_t(shape_numel(outer)), fill);
        std::copy(v.begin(), v.end(), padded.begin() + lead * C * S);
        return Tensor::from(ctx, outer, padded);
      };
      Tensor X = inside(place(x, nan)), GY = inside(place(gy, nan)), G = Tensor::from(ctx, {C}, gamma);
      Tensor B = Tensor::from(ctx, {C}, beta), RM = Tensor::from(ctx, {C}, rm), RV = Tensor::from(ctx, {C}, rv);
      const Tensor y_outer = place({}, sentinel), gx_outer = place({}, sentinel);
      Tensor Y = inside(y_outer), GX = inside(gx_outer);
      Tensor DG = Tensor::empty(ctx, {C}), DB = Tensor::empty(ctx, {C});
      Recorder rec(ctx);
      bn.forward(rec, X, G, B, RM, RV, Y, training);
      bn.backward(rec, X, Y, GY, GX, DG, DB);
      rec.run();
      ref::BnResult f = ref::batchnorm_forward(x, N, C, S, gamma, beta, rm, rv, training);
      std::vector<float> y, g, gx(x.size()), dg(static_cast<size_t>(C)), db(static_cast<size_t>(C));
      reference_activation(c.act, param, f.y, gy, y, g);
      ref::batchnorm_backward(x, g, N, C, S, gamma, f, training, gx, dg, db);
      INFO(shape_string(c.shape) << " " << act_name(c.act) << (training ? " train" : " eval") << (c.offset ? " off a vec4" : "")
                                 << (plan == BnPlan::Split ? ", split" : ", per channel"));
      // Nothing stored outside the outputs: their other sample still holds the sentinel.
      for (const Tensor* t : {&y_outer, &gx_outer}) {
        const std::vector<float> all = t->download();
        const auto other = all.begin() + (c.offset ? 0 : N * C * S);
        CHECK(std::all_of(other, other + C * S, [&](float v) { return v == sentinel; }));
      }
      CHECK(test::max_scaled_error(Y.download(), y) < 1e-5);
      CHECK(test::max_scaled_error(GX.download(), gx) < 1e-4);
      CHECK(test::max_scaled_error(DG.download(), dg) < 1e-4);
      CHECK(test::max_scaled_error(DB.download(), db) < 1e-4);
      CHECK(test::max_scaled_error(RM.download(), rm) < 1e-6);
      CHECK(test::max_scaled_error(RV.download(), rv) < 1e-6);
    }
}

TEST_CASE("Max pooling 2-D and 3-D matches the reference, argmax included", "[kernels][ops]") {
  Context& ctx = test::context();
  struct Case {
    Shape shape;
    std::array<int, 3> k, s, p;
  };
  for (const Case& c : {Case{{2, 3, 9, 11}, {1, 3, 3}, {0, 0, 0}, {0, 0, 0}}, Case{{2, 2, 7, 6}, {1, 2, 2}, {0, 2, 2}, {0, 1, 1}},
                        Case{{1, 4, 24, 24}, {1, 3, 3}, {0, 2, 2}, {0, 1, 1}}, Case{{2, 3, 6, 6, 6}, {2, 2, 2}, {0, 0, 0}, {0, 0, 0}},
                        Case{{1, 2, 33, 33, 33}, {2, 2, 2}, {0, 0, 0}, {0, 0, 0}}, Case{{3, 1, 5, 7, 9}, {3, 3, 3}, {2, 2, 2}, {1, 1, 1}},
                        // Rows of whole vec4s (four positions per invocation): in the forward and the
                        // scatter (planes of whole vec4s), in both passes (overlapping windows), in the
                        // backward only.
                        Case{{2, 3, 6, 16, 16}, {2, 2, 2}, {0, 0, 0}, {0, 0, 0}}, Case{{2, 2, 24, 24}, {1, 3, 3}, {0, 2, 2}, {0, 1, 1}},
                        Case{{2, 3, 4, 12, 12}, {2, 3, 3}, {0, 2, 2}, {0, 1, 1}},
                        // Four consecutive dst elements an invocation where rows are not whole vec4s:
                        // groups that cross rows and planes (forward, scatter), rows, slices and planes
                        // (3-D), and in the gathering backward.
                        Case{{1, 4, 9, 9}, {1, 3, 3}, {0, 0, 0}, {0, 0, 0}}, Case{{2, 2, 6, 6, 6}, {2, 2, 2}, {0, 0, 0}, {0, 0, 0}},
                        Case{{1, 4, 7, 7}, {1, 3, 3}, {0, 2, 2}, {0, 1, 1}}}) {
    MaxPool pool(ctx, c.shape, c.k, c.s, c.p);
    const Shape& ys = pool.output_shape();
    // Distinct values so the argmax is unique.
    std::vector<float> x(size_t(shape_numel(c.shape)));
    std::iota(x.begin(), x.end(), 0.0f);
    std::shuffle(x.begin(), x.end(), std::mt19937(7));
    auto gy = test::random_values(size_t(shape_numel(ys)), 8);
    Tensor X = Tensor::from(ctx, c.shape, x), Y = Tensor::empty(ctx, ys), GY = Tensor::from(ctx, ys, gy), GX = Tensor::empty(ctx, c.shape);
    Recorder rec(ctx);
    pool.forward(rec, X, Y);
    pool.backward(rec, GY, GX);
    rec.run();
    const bool three = c.shape.size() == 5;
    ref::PoolGeom g{c.shape[0] * c.shape[1], {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {0, 0, 0}};
    for (int a = three ? 0 : 1; a < 3; ++a) {
      const size_t i = size_t(2 + a - (three ? 0 : 1));
      g.in[a] = c.shape[i], g.out[a] = ys[i], g.k[a] = c.k[a], g.s[a] = c.s[a] ? c.s[a] : c.k[a], g.p[a] = c.p[a];
    }
    std::vector<float> y(size_t(shape_numel(ys))), gx(x.size());
    std::vector<int64_t> am;
    ref::maxpool_forward(g, x, y, am);
    ref::maxpool_backward(g, gy, am, gx);
    INFO(shape_string(c.shape) << " -> " << shape_string(ys));
    CHECK(Y.download() == y);
    CHECK(test::max_scaled_error(GX.download(), gx) < 1e-6);
  }
}

TEST_CASE("Softmax over any axis matches the reference and is stable", "[kernels][ops]") {
  Context& ctx = test::context();
  for (auto [shape, axis] : std::vector<std::pair<Shape, int>>{{{3, 4, 5}, 1}, {{6, 7}, 0}, {{2, 11}, 1}, {{300, 2, 9}, -1}, {{3, 5, 12}, 1},
                                                                           {{3, 17}, 1}, {{2, 20, 8}, 1}}) {
    // (inner 12 and 8: four lines per invocation through vec4s; axes of 17 and 20: a loop of any
    // length, the others unrolled)
    auto x = test::random_values(size_t(shape_numel(shape)), 9, -30, 30), gy = test::random_values(x.size(), 10);
    x[0] = 1e4f;  // stays finite: the maximum is subtracted first
    Tensor X = Tensor::from(ctx, shape, x), Y = Tensor::empty(ctx, shape), GY = Tensor::from(ctx, shape, gy), GX = Tensor::empty(ctx, shape);
    Recorder rec(ctx);
    softmax_forward(rec, X, Y, axis);
    softmax_backward(rec, Y, GY, GX, axis);
    rec.run();
    const int a = axis < 0 ? axis + int(shape.size()) : axis;
    int64_t outer = 1, inner = 1;
    for (int i = 0; i < a; ++i) outer *= shape[size_t(i)];
    for (size_t i = size_t(a) + 1; i < shape.size(); ++i) inner *= shape[i];
    std::vector<float> y(x.size()), gx(x.size());
    ref::softmax(x, outer, shape[size_t(a)], inner, y);
    ref::softmax_backward(y, gy, outer, shape[size_t(a)], inner, gx);
    INFO(shape_string(shape) << " axis " << axis);
    CHECK(test::max_scaled_error(Y.download(), y) < 1e-6);
    CHECK(test::max_scaled_error(GX.download(), gx) < 1e-6);
  }
}

TEST_CASE("The fused weighted BCE, plain BCE and IoU counts match the reference", "[kernels][ops]") {
  Context& ctx = test::context();
  // N = 5 and 50: scalar; 12: a vec4 a lane; 32768: two for the weighted loss's dV (weighted_bce.comp's R).
  for (auto [B, K, N] : std::vector<std::array<int64_t, 3>>{{1, 1, 5}, {2, 3, 50}, {2, 3, 12}, {3, 11, 32768}}) {
    auto V = test::random_values(size_t(B * K * N), 11, 0.001f, 0.999f), logits = test::random_values(size_t(B * K), 12);
    std::vector<float> p(size_t(B * K)), t(size_t(B * N));
    for (int64_t b = 0; b < B; ++b) {
      double s = 0;
      for (int64_t k = 0; k < K; ++k) s += std::exp(logits[size_t(b * K + k)]);
      for (int64_t k = 0; k < K; ++k) p[size_t(b * K + k)] = float(std::exp(logits[size_t(b * K + k)]) / s);
    }
    auto tv = test::random_values(t.size(), 13, 0, 1);
    for (size_t i = 0; i < t.size(); ++i) t[i] = tv[i] > 0.6f ? 1.0f : 0.0f;
    V[0] = 0.0f;  // r may hit the clamp: the gradient is zero there
    WeightedBce loss(ctx, B, K, N);
    Tensor TV = Tensor::from(ctx, {B, K, N}, V), TP = Tensor::from(ctx, {B, K}, p), TT = Tensor::from(ctx, {B, N}, t);
    Tensor L = Tensor::empty(ctx, {1}), DV = Tensor::empty(ctx, {B, K, N}), DP = Tensor::empty(ctx, {B, K});
    Tensor L2 = Tensor::empty(ctx, {1}), DR = Tensor::empty(ctx, {B, N}), C = Tensor::empty(ctx, {B, 2, 4}), C1 = Tensor::empty(ctx, {B, 2, 1});
    Tensor R = Tensor::from(ctx, {B, N}, std::vector<float>(V.begin(), V.begin() + B * N));
    const std::vector<float> th{0.2f, 0.3f, 0.4f, 0.5f};
    Recorder rec(ctx);
    loss.forward_backward(rec, TV, TP, TT, L, DV, DP);
    bce(rec, R, TT, L2, DR);
    iou_counts(rec, R, TT, th, C);
    iou_counts(rec, R, TT, {0.7f}, C1);  // the count of thresholds is specialised: another variant
    rec.run();
    std::vector<float> dv(V.size()), dp(p.size()), dr(t.size());
    const double want = ref::weighted_bce(V, p, t, B, K, N, 1e-7f, dv, dp);
    const double want2 = ref::bce(std::span<const float>(V).first(size_t(B * N)), t, 1e-7f, dr);
    INFO(B << "x" << K << "x" << N);
    CHECK(L.download()[0] == Approx(want).epsilon(1e-5));
    CHECK(test::max_scaled_error(DV.download(), dv) < 1e-6);
    CHECK(test::max_scaled_error(DP.download(), dp) < 1e-5);
    CHECK(L2.download()[0] == Approx(want2).epsilon(1e-5));
    CHECK(test::max_scaled_error(DR.download(), dr) < 1e-6);
    CHECK(C.download() == ref::iou_counts(std::span<const float>(V).first(size_t(B * N)), t, B, th));
    CHECK(C1.download() == ref::iou_counts(std::span<const float>(V).first(size_t(B * N)), t, B, {0.7f}));
  }
}

TEST_CASE("Adam and SGD, with weight decay, global-norm clipping and a per-buffer learning rate, match the reference", "[kernels][ops]") {
  Context& ctx = test::context();
  for (auto kind : {OptimizerConfig::Adam, OptimizerConfig::Sgd})
    for (float max_norm : {0.0f, 0.5f}) {
      OptimizerConfig cfg{kind, kind == OptimizerConfig::Adam ? 1e-2f : 0.1f, 0.9f, 0.999f, 1e-8f, 0.01f, max_norm};
      std::vector<std::vector<float>> w{test::random_values(1001, 1), test::random_values(7, 2)};
      std::vector<std::vector<float>> m{std::vector<float>(1001), std::vector<float>(7)}, v = m;
      std::vector<std::pair<Tensor, Tensor>> params;
      std::vector<Tensor> grads;
      for (auto& wi : w) {
        Tensor P = Tensor::from(ctx, {int64_t(wi.size())}, wi), G = Tensor::empty(ctx, {int64_t(wi.size())});
        params.push_back({P, G});
        grads.push_back(G);
      }
      Optimizer opt(ctx, cfg, params);
      opt.slots()[1].lr_scale = 3.0f;  // a param group of its own rate
      const float lr[2] = {cfg.lr, cfg.lr * 3.0f};
      for (int64_t step = 1; step <= 3; ++step) {
        std::vector<std::vector<float>> g{test::random_values(1001, uint32_t(10 + step)), test::random_values(7, uint32_t(20 + step))};
        double sq = 0;
        for (auto& gi : g)
          for (float x : gi) sq += double(x) * x;
        const float clip = max_norm > 0 ? float(std::min(1.0, max_norm / (std::sqrt(sq) + 1e-6))) : 1.0f;
        for (size_t i = 0; i < g.size(); ++i) grads[i].upload(g[i]);
        Recorder rec(ctx);
        opt.step(rec, step);
        rec.run();
        for (size_t i = 0; i < g.size(); ++i) {
          if (kind == OptimizerConfig::Adam)
            ref::adam_step(w[i], g[i], m[i], v[i], step, lr[i], cfg.beta1, cfg.beta2, cfg.eps, cfg.weight_decay, clip);
          else
            ref::sgd_step(w[i], g[i], m[i], step, lr[i], cfg.beta1, cfg.weight_decay, clip);
        }
      }
      for (size_t i = 0; i < w.size(); ++i) {
        INFO((kind == OptimizerConfig::Adam ? "adam" : "sgd") << " clip " << max_norm << " buffer " << i);
        CHECK(test::max_scaled_error(params[i].first.download(), w[i]) < 1e-6);
      }
    }
}

TEST_CASE("Philox on the device gives the Random123 known answers and the CPU generator's bits", "[kernels][ops]") {
  // Known-answer vectors of Philox4x32-10 (Random123's kat_vectors).
  CHECK(kernels::philox4x32({0, 0, 0, 0}, {0, 0}) == std::array<uint32_t, 4>{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u});
  CHECK(kernels::philox4x32({~0u, ~0u, ~0u, ~0u}, {~0u, ~0u}) ==
        std::array<uint32_t, 4>{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu});
  Context& ctx = test::context();
  const int64_t n = 100003;
  Tensor U = Tensor::empty(ctx, {n}), Nn = Tensor::empty(ctx, {n}), U2 = Tensor::empty(ctx, {n});
  Recorder rec(ctx);
  random_uniform(rec, U, 0x123456789abcdefull, 3, -2.0f, 5.0f);
  random_uniform(rec, U2, 0x123456789abcdefull, 4, -2.0f, 5.0f);
  random_normal(rec, Nn, 42, 0, 1.0f, 2.0f);
  rec.run();
  auto u = U.download(), u2 = U2.download(), nn = Nn.download();
  std::vector<float> want(static_cast<size_t>(n));
  random_fill_reference(want, 0x123456789abcdefull, 3, false, -2.0f, 5.0f);
  for (int64_t i : {int64_t(0), int64_t(1), int64_t(5), n - 1}) CHECK(u[size_t(i)] == Approx(want[size_t(i)]).margin(1e-6));
  double mu = 0, var = 0, umin = 1e9, umax = -1e9;
  for (float x : nn) mu += x;
  mu /= double(n);
  for (float x : nn) var += (x - mu) * (x - mu);
  var /= double(n);
  for (float x : u) umin = std::min(umin, double(x)), umax = std::max(umax, double(x));
  CHECK(mu == Approx(1.0).margin(0.03));
  CHECK(std::sqrt(var) == Approx(2.0).margin(0.03));
  CHECK(umin >= -2.0);
  CHECK(umax < 5.0);
  CHECK(u != u2);  // streams differ
  // Whole vec4s (one vector store a block) and a fill at an odd offset of odd length (element
  // stores, the last block cut short) give each element the CPU generator's value.
  const int64_t m = 4096;
  Tensor Big = Tensor::empty(ctx, {m + 5});
  const Tensor whole = Big.slice(0, m), odd = Big.slice(m - 1003, m - 2);  // odd: 1001 elements at offset m - 1003
  random_normal(rec, whole, 9, 2, 0.5f, 3.0f);
  rec.run();
  auto wv = Big.download();
  random_uniform(rec, odd, 9, 2, -1.0f, 1.0f);
  rec.run();
  auto ov = Big.download();
  std::vector<float> wn(static_cast<size_t>(m)), ou(1001);
  random_fill_reference(wn, 9, 2, true, 0.5f, 3.0f);
  random_fill_reference(ou, 9, 2, false, -1.0f, 1.0f);
  for (size_t i = 0; i < wn.size(); ++i) {
    INFO("element " << i);
    CHECK(wv[i] == Approx(wn[i]).margin(1e-4));  // the device's log, sin and cos against the CPU's
    if (i < ou.size()) CHECK(ov[size_t(m - 1003) + i] == Approx(ou[i]).margin(1e-6));
  }
  CHECK(ov[size_t(m - 1004)] == wv[size_t(m - 1004)]);  // outside the odd fill: untouched
  CHECK(ov[size_t(m - 2)] == wv[size_t(m - 2)]);
}

// 22 x 1030 -> 1031: a batch of a few columns against a long K both ways (lanes along K).
TEST_CASE("Linear layers match y = x W^T + b and its gradients", "[kernels][ops][conv]") {
  Context& ctx = test::context();
  for (auto [B, I, O] : std::vector<std::array<int64_t, 3>>{{5, 7, 3}, {1, 8192, 64}, {22, 130, 11}, {22, 1030, 1031}}) {
    Linear lin(ctx, B, I, O);
    auto x = test::random_values(size_t(B * I), 1), w = test::random_values(size_t(O * I), 2), b = test::random_values(size_t(O), 3);
    auto gy = test::random_values(size_t(B * O), 4);
    Tensor X = Tensor::from(ctx, {B, I}, x), W = Tensor::from(ctx, {O, I}, w), Bb = Tensor::from(ctx, {O}, b);
    Tensor GY = Tensor::from(ctx, {B, O}, gy), Y = Tensor::empty(ctx, {B, O}), GX = Tensor::empty(ctx, {B, I});
    Tensor GW = Tensor::empty(ctx, {O, I}), GB = Tensor::empty(ctx, {O});
    Recorder rec(ctx);
    lin.forward(rec, X, W, Bb, Y);
    lin.backward_data(rec, GY, W, GX);
    lin.backward_weight(rec, X, GY, GW, GB);
    rec.run();
    std::vector<float> y(size_t(B * O)), gx(x.size()), gw(w.size()), gb(size_t(O), 0.0f);
    ref::gemm(false, true, int(B), int(O), int(I), 1, x, w, 0, y);
    for (int64_t i = 0; i < B; ++i)
      for (int64_t o = 0; o < O; ++o) y[size_t(i * O + o)] += b[size_t(o)], gb[size_t(o)] += gy[size_t(i * O + o)];
    ref::gemm(false, false, int(B), int(I), int(O), 1, gy, w, 0, gx);
    ref::gemm(true, false, int(O), int(I), int(B), 1, gy, x, 0, gw);
    INFO(B << "x" << I << " -> " << O);
    CHECK(test::max_scaled_error(Y.download(), y) < 1e-5 * std::sqrt(double(I)));
    CHECK(test::max_scaled_error(GX.download(), gx) < 1e-5 * std::sqrt(double(O)));
    CHECK(test::max_scaled_error(GW.download(), gw) < 1e-5 * std::sqrt(double(B)));
    CHECK(test::max_scaled_error(GB.download(), gb) < 1e-5);
  }
}

TEST_CASE("Concatenation and slicing along channels are inverse copies", "[kernels][ops]") {
  Context& ctx = test::context();
  auto a = test::random_values(2 * 3 * 10, 1), b = test::random_values(2 * 5 * 10, 2);
  Tensor A = Tensor::from(ctx, {2, 3, 10}, a), B = Tensor::from(ctx, {2, 5, 10}, b), C = Tensor::empty(ctx, {2, 8, 10});
  Tensor A2 = Tensor::empty(ctx, {2, 3, 10}), B2 = Tensor::empty(ctx, {2, 5, 10});
  Recorder rec(ctx);
  concat_channels(rec, {A, B}, C);
  slice_channels(rec, C, 0, A2);
  slice_channels(rec, C, 3, B2);
  rec.run();
  auto c = C.download();
  CHECK(c[0] == a[0]);
  CHECK(c[30] == b[0]);       // sample 0, channel 3
  CHECK(c[80] == a[30]);      // sample 1, channel 0
  CHECK(A2.download() == a);
  CHECK(B2.download() == b);
  CHECK_THROWS_WITH(concat_channels(rec, {A, A}, C), Catch::Contains("concat_channels: inputs have 6 channels"));
}

TEST_CASE("Bandwidth-bound kernels refuse bad shapes before recording", "[kernels][ops]") {
  Context& ctx = test::context();
  Tensor a = Tensor::empty(ctx, {2, 3, 4, 4}), b = Tensor::empty(ctx, {2, 3, 4, 5}), c3 = Tensor::empty(ctx, {3});
  Recorder rec(ctx);
  CHECK_THROWS_WITH(activation_forward(rec, Act::Relu, a, b, 0), Catch::Contains("relu: shapes 2x3x4x4 and 2x3x4x5 differ in size"));
  CHECK_THROWS_WITH(MaxPool(ctx, {1, 1, 2, 2}, {1, 3, 3}), Catch::Contains("maxpool2d: kernel 3 larger than the padded input 1x1x2x2"));
  CHECK_THROWS_WITH(MaxPool(ctx, {1, 1, 0, 2}, {1, 2, 2}), Catch::Contains("maxpool2d: zero-sized input"));
  const uint32_t max_channels = ctx.profile().max_workgroup_count[1];  // the apply pass's grid: a channel per row
  CHECK_THROWS_WITH(BatchNorm(ctx, {1, int64_t(max_channels) + 1, 1}), Catch::Contains("batchnorm: input 1x" + std::to_string(max_channels + 1) +
                                                                                       "x1 needs more workgroups than this device allows"));
  BatchNorm bn(ctx, {2, 3, 4, 4});
  CHECK_THROWS_WITH(bn.forward(rec, a, Tensor::empty(ctx, {4}), c3, c3, c3, a, true),
                    Catch::Contains("batchnorm forward: weight is 4, expected 3 for input 2x3x4x4"));
  CHECK_THROWS_WITH(softmax_forward(rec, a, b, 1), Catch::Contains("softmax: shapes differ"));
  CHECK_THROWS_WITH(softmax_forward(rec, a, a, 4), Catch::Contains("softmax: axis 4 out of range"));
  CHECK_THROWS_WITH(WeightedBce(ctx, 2, 0, 5), Catch::Contains("weighted_bce: zero-sized problem"));
  WeightedBce wb(ctx, 2, 3, 5);
  CHECK_THROWS_WITH(wb.forward_backward(rec, Tensor::empty(ctx, {2, 3, 4}), Tensor::empty(ctx, {2, 3}), Tensor::empty(ctx, {2, 5}),
                                        Tensor::empty(ctx, {1}), Tensor(), Tensor()),
                    Catch::Contains("weighted_bce: V is 2x3x4, expected 2x3x5"));
  CHECK_THROWS_WITH(iou_counts(rec, a, b, {0.5f}, c3), Catch::Contains("iou: pred 2x3x4x4 and target 2x3x4x5 differ"));
  CHECK_THROWS_WITH(Linear(ctx, 2, 0, 3), Catch::Contains("linear: zero-sized layer: batch 2, 0 -> 3"));
  CHECK(rec.dispatches() == 0);
}

// The passes' operands against the shapes each op was planned for: every mismatch is refused,
// naming the op, before anything is recorded.
TEST_CASE("Pooling, linear, loss, optimizer and channel kernels refuse mismatched operands before recording", "[kernels][ops]") {
  Context& ctx = test::context();
  Recorder rec(ctx);
  auto t = [&](const Shape& s) { return Tensor::empty(ctx, s); };
  MaxPool pool(ctx, {2, 3, 4, 4}, {1, 2, 2});
  CHECK_THROWS_WITH(pool.forward(rec, t({2, 3, 4, 5}), t({2, 3, 2, 2})), Catch::Contains("maxpool forward: input is 2x3x4x5, expected 2x3x4x4"));
  CHECK_THROWS_WITH(pool.forward(rec, t({2, 3, 4, 4}), t({2, 3, 2, 3})), Catch::Contains("maxpool forward: output is 2x3x2x3, expected 2x3x2x2"));
  CHECK_THROWS_WITH(pool.backward(rec, t({2, 3, 2, 3}), t({2, 3, 4, 4})), Catch::Contains("maxpool backward: output gradient is 2x3x2x3, expected 2x3x2x2"));
  Linear lin(ctx, 2, 5, 3);
  CHECK_THROWS_WITH(lin.forward(rec, t({2, 4}), t({3, 5}), t({3}), t({2, 3})), Catch::Contains("linear forward: input is 2x4, expected 2x5"));
  CHECK_THROWS_WITH(lin.forward(rec, t({2, 5}), t({3, 4}), t({3}), t({2, 3})), Catch::Contains("linear forward: weight is 3x4, expected 3x5"));
  CHECK_THROWS_WITH(lin.backward_data(rec, t({2, 4}), t({3, 5}), t({2, 5})), Catch::Contains("linear backward_data: output gradient is 2x4, expected 2x3"));
  CHECK_THROWS_WITH(lin.backward_weight(rec, t({2, 5}), t({2, 3}), t({3, 4}), t({3})), Catch::Contains("linear backward_weight: weight is 3x4, expected 3x5"));
  CHECK_THROWS_WITH(bce(rec, t({2, 5}), t({2, 4}), t({1}), t({2, 5})), Catch::Contains("bce: t is 2x4, expected 2x5"));
  CHECK_THROWS_WITH(Optimizer(ctx, OptimizerConfig{}, {{t({4}), t({5})}}), Catch::Contains("optimizer: parameter 4 and gradient 5 differ"));
  CHECK_THROWS_WITH(scale(rec, 2.0f, t({4}), t({5})), Catch::Contains("scale: shapes 4 and 5 differ in size"));
  CHECK_THROWS_WITH(concat_channels(rec, {t({2, 3, 4}), t({2, 1, 4})}, t({2, 5, 4})), Catch::Contains("concat_channels: inputs have 4 channels, output 2x5x4"));
  CHECK_THROWS_WITH(concat_channels(rec, {t({2, 3, 4}), t({1, 1, 4})}, t({2, 4, 4})), Catch::Contains("concat_channels: 1x1x4 at channel 3 does not fit 2x4x4"));
  CHECK_THROWS_WITH(slice_channels(rec, t({2, 3, 4}), 2, t({2, 2, 4})), Catch::Contains("slice_channels: 2x2x4 at channel 2 does not fit 2x3x4"));
  CHECK(rec.dispatches() == 0);
  BatchNorm bn(ctx, {2, 3, 4, 4});  // its backward needs a forward: recorded, then the refusal records nothing more
  const Tensor c3 = t({3}), x = t({2, 3, 4, 4});
  bn.forward(rec, x, c3, c3, c3, c3, x, true);
  const size_t recorded = rec.dispatches();
  CHECK_THROWS_WITH(bn.backward(rec, x, x, t({2, 3, 4, 5}), x, c3, c3), Catch::Contains("batchnorm backward"));
  CHECK(rec.dispatches() == recorded);
}

TEST_CASE("fast_div's multiply-and-shift constants divide every 31-bit number exactly", "[kernels][ops]") {
  std::mt19937 rng(7);
  std::vector<uint32_t> divisors;
  for (uint32_t d = 1; d <= 4100; ++d) divisors.push_back(d);
  for (int i = 0; i < 2000; ++i) divisors.push_back(1 + rng() % 0x7fffffffu);
  for (uint32_t e = 0; e <= 31; ++e) divisors.push_back(1u << e), divisors.push_back((1u << e) + 1), divisors.push_back((1u << e) - 1 + (e == 0));
  for (uint32_t d : divisors) {
    if (d > (1u << 31)) continue;  // numerators are below 2^31: larger divisors are not needed
    const FastDivisor f = fast_divisor(d);
    for (uint32_t a : {0u, 1u, d - 1, d, d + 1, 2 * d - 1, 0x7fffffffu, 0x7ffffffeu, uint32_t(rng() % 0x80000000u),
                       uint32_t(rng() % 0x80000000u)}) {
      if (a > 0x7fffffffu) continue;
      INFO(a << " / " << d);
      REQUIRE(fast_div(a, f) == a / d);
    }
  }
  CHECK_THROWS_WITH(fast_divisor(0), Catch::Contains("fast_divisor: divisor 0 out of range"));
}
