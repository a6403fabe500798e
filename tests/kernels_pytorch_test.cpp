// The kernels against PyTorch: tensors written by tests/reference/make_reference.py (inputs,
// parameters, outputs and autograd gradients, fixed seeds), compared element by element with
// |engine - torch| <= atol + rtol |torch|. Tolerances: element-wise ops atol 1e-6, rtol 1e-5
// (float32 rounding of one expression); anything with a sum (convolutions, linear, batch
// norm, softmax, losses, the chain) atol 1e-5, rtol 1e-4; optimizer states after three steps
// atol 1e-6, rtol 1e-5. No PyTorch is needed to run this.
#include <filesystem>

#include "engine/safetensors.hpp"
#include "kernels/activation.hpp"
#include "kernels/batchnorm.hpp"
#include "kernels/conv.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/linear.hpp"
#include "kernels/loss.hpp"
#include "kernels/optimizer.hpp"
#include "kernels/pool.hpp"
#include "kernels/softmax.hpp"
#include "reference_case.hpp"
#include "support.hpp"

using namespace nvs;
using namespace nvs::kernels;

namespace {

constexpr double kPointwiseAtol = 1e-6, kPointwiseRtol = 1e-5;
constexpr double kSumAtol = 1e-5, kSumRtol = 1e-4;

using Case = test::ReferenceCase;

// Every element within atol + rtol |want|; on failure the worst element is named.
void check_close(const Case& c, const std::string& what, const std::vector<float>& got, const std::vector<float>& want,
                 double atol, double rtol) {
  INFO(c.name << ": " << what);
  REQUIRE(got.size() == want.size());
  size_t worst = 0;
  double worst_excess = -1;
  for (size_t i = 0; i < got.size(); ++i) {
    const double excess = std::fabs(double(got[i]) - want[i]) - (atol + rtol * std::fabs(double(want[i])));
    if (excess > worst_excess) worst_excess = excess, worst = i;
  }
  INFO("worst element " << worst << ": engine " << got[worst] << ", torch " << want[worst]);
  CHECK(worst_excess <= 0);
}

void check_close(const Case& c, const std::string& name, const Tensor& got, double atol, double rtol) {
  check_close(c, name, got.download(), c.values(name), atol, rtol);
}

std::array<int, 3> axes(int v) { return {v, v, v}; }

}  // namespace

TEST_CASE("Convolutions and linear layers agree with PyTorch", "[kernels][pytorch][conv]") {
  Context& ctx = test::context();
  for (const char* name : {"conv2d_k3s1p1", "conv2d_k3s2p1", "conv2d_k3p2d2_nobias", "conv2d_k1", "conv3d_k3p1", "conv3d_k4p2",
                           "conv_transpose3d_k4s2p1_nobias", "conv_transpose3d_k1", "conv_transpose3d_k3s2p1op1"}) {
    Case c(name);
    const std::string op = c.file.metadata.at("op");
    const bool transposed = op == "conv_transpose3d";
    ConvSpec spec = transposed ? ConvSpec::conv_transpose3d(c.meta_int("kernel"), c.meta_int("stride"), c.meta_int("padding"),
                                                            c.meta_int("output_padding"))
                    : op == "conv2d" ? ConvSpec::conv2d(c.meta_int("kernel"), c.meta_int("stride"), c.meta_int("padding"),
                                                        c.meta_int("dilation"))
                                     : ConvSpec::conv3d(c.meta_int("kernel"), c.meta_int("stride"), c.meta_int("padding"),
                                                        c.meta_int("dilation"));
    const Shape& ws = c.shape("weight");
    Conv conv(ctx, spec, c.shape("x"), transposed ? ws[1] : ws[0]);
    REQUIRE(conv.output_shape() == c.shape("out"));
    const bool bias = c.has("bias");
    Tensor X = c.device("x"), W = c.device("weight"), B = bias ? c.device("bias") : Tensor(), GY = c.device("grad_out");
    Tensor Y = Tensor::empty(ctx, conv.output_shape()), GX = Tensor::empty(ctx, X.shape()), GW = Tensor::empty(ctx, ws);
    Tensor GB = bias ? Tensor::empty(ctx, B.shape()) : Tensor();
    Recorder rec(ctx);
    conv.forward(rec, X, W, B, Y);
    conv.backward_data(rec, GY, W, GX);
    conv.backward_weight(rec, X, GY, GW, GB);
    rec.run();
    check_close(c, "out", Y, kSumAtol, kSumRtol);
    check_close(c, "grad_x", GX, kSumAtol, kSumRtol);
    check_close(c, "grad_weight", GW, kSumAtol, kSumRtol);
    if (bias) check_close(c, "grad_bias", GB, kSumAtol, kSumRtol);
  }

  Case c("linear");
  const Shape &xs = c.shape("x"), &ws = c.shape("weight");
  Linear lin(ctx, xs[0], xs[1], ws[0]);
  Tensor X = c.device("x"), W = c.device("weight"), B = c.device("bias"), GY = c.device("grad_out");
  Tensor Y = Tensor::empty(ctx, c.shape("out")), GX = Tensor::empty(ctx, xs), GW = Tensor::empty(ctx, ws);
  Tensor GB = Tensor::empty(ctx, B.shape());
  Recorder rec(ctx);
  lin.forward(rec, X, W, B, Y);
  lin.backward_data(rec, GY, W, GX);
  lin.backward_weight(rec, X, GY, GW, GB);
  rec.run();
  check_close(c, "out", Y, kSumAtol, kSumRtol);
  check_close(c, "grad_x", GX, kSumAtol, kSumRtol);
  check_close(c, "grad_weight", GW, kSumAtol, kSumRtol);
  check_close(c, "grad_bias", GB, kSumAtol, kSumRtol);
}

TEST_CASE("Max pooling agrees with PyTorch", "[kernels][pytorch]") {
  Context& ctx = test::context();
  for (const char* name : {"maxpool2d_k3", "maxpool2d_k2s2p1", "maxpool3d_k2", "maxpool2d_k2"}) {
    Case c(name);
    MaxPool pool(ctx, c.shape("x"), axes(c.meta_int("kernel")), axes(c.meta_int("stride")), axes(c.meta_int("padding")));
    REQUIRE(pool.output_shape() == c.shape("out"));
    Tensor Y = Tensor::empty(ctx, pool.output_shape()), GX = Tensor::empty(ctx, c.shape("x"));
    Recorder rec(ctx);
    pool.forward(rec, c.device("x"), Y);
    pool.backward(rec, c.device("grad_out"), GX);
    rec.run();
    check_close(c, "out", Y, 0, 0);  // a max is exact
    check_close(c, "grad_x", GX, 0, 0);
  }
}

TEST_CASE("Batch norm in training and eval mode agrees with PyTorch", "[kernels][pytorch]") {
  Context& ctx = test::context();
  for (const char* name : {"batchnorm2d_train", "batchnorm2d_eval", "batchnorm3d_train", "batchnorm3d_eval"}) {
    Case c(name);
    const bool training = c.meta_int("training") != 0;
    const Shape& xs = c.shape("x");
    BatchNorm bn(ctx, xs, Act::Identity, 0.0f, c.meta_float("eps"), c.meta_float("momentum"));
    Tensor RM = c.device("running_mean"), RV = c.device("running_var"), G = c.device("weight");
    Tensor Y = Tensor::empty(ctx, xs), GX = Tensor::empty(ctx, xs), DG = Tensor::empty(ctx, G.shape()), DB = Tensor::empty(ctx, G.shape());
    Tensor X = c.device("x");
    Recorder rec(ctx);
    bn.forward(rec, X, G, c.device("bias"), RM, RV, Y, training);
    bn.backward(rec, X, Y, c.device("grad_out"), GX, DG, DB);
    rec.run();
    check_close(c, "out", Y, kSumAtol, kSumRtol);
    check_close(c, "grad_x", GX, kSumAtol, kSumRtol);
    check_close(c, "grad_weight", DG, kSumAtol, kSumRtol);
    check_close(c, "grad_bias", DB, kSumAtol, kSumRtol);
    if (training) {
      check_close(c, "running_mean_out", RM, kSumAtol, kSumRtol);
      check_close(c, "running_var_out", RV, kSumAtol, kSumRtol);
    } else {  // eval mode leaves the running statistics alone
      check_close(c, "running_mean", RM, 0, 0);
      check_close(c, "running_var", RV, 0, 0);
    }
  }
}

TEST_CASE("Activations, clamp and softmax agree with PyTorch", "[kernels][pytorch]") {
  Context& ctx = test::context();
  const std::pair<const char*, Act> acts[] = {
      {"relu", Act::Relu}, {"elu", Act::Elu}, {"leaky_relu", Act::LeakyRelu}, {"sigmoid", Act::Sigmoid}, {"clamp01", Act::Clamp01}};
  for (auto [name, act] : acts) {
    Case c(name);
    const float param = act == Act::LeakyRelu ? c.meta_float("negative_slope") : act == Act::Elu ? c.meta_float("alpha") : 0.0f;
    Tensor X = c.device("x"), Y = Tensor::empty(ctx, X.shape()), GX = Tensor::empty(ctx, X.shape());
    Recorder rec(ctx);
    activation_forward(rec, act, X, Y, param);
    activation_backward(rec, act, act == Act::Clamp01 ? X : Y, c.device("grad_out"), GX, param);
    rec.run();
    check_close(c, "out", Y, kPointwiseAtol, kPointwiseRtol);
    check_close(c, "grad_x", GX, kPointwiseAtol, kPointwiseRtol);
  }
  for (const char* name : {"softmax_dim1", "softmax_dim0"}) {
    Case c(name);
    const int dim = c.meta_int("dim");
    Tensor X = c.device("x"), Y = Tensor::empty(ctx, X.shape()), GX = Tensor::empty(ctx, X.shape());
    Recorder rec(ctx);
    softmax_forward(rec, X, Y, dim);
    softmax_backward(rec, Y, c.device("grad_out"), GX, dim);
    rec.run();
    check_close(c, "out", Y, kSumAtol, kSumRtol);
    check_close(c, "grad_x", GX, kSumAtol, kSumRtol);
  }
}

// The backward of add passes grad_out to both inputs as it is, and that of a concatenation is
// its slices, which the decoder takes with slice_channels.
TEST_CASE("Add, scale, concat and the slices of its gradient agree with PyTorch", "[kernels][pytorch]") {
  Context& ctx = test::context();
  {
    Case c("add");
    Tensor Y = Tensor::empty(ctx, c.shape("out"));
    Recorder rec(ctx);
    add(rec, c.device("x"), c.device("y"), Y);
    rec.run();
    check_close(c, "out", Y, kPointwiseAtol, kPointwiseRtol);
    check_close(c, "grad_x", c.values("grad_out"), c.values("grad_x"), 0, 0);
    check_close(c, "grad_y", c.values("grad_out"), c.values("grad_y"), 0, 0);
  }
  {
    Case c("scale");
    const float factor = c.meta_float("factor");
    Tensor Y = Tensor::empty(ctx, c.shape("out")), GX = Tensor::empty(ctx, c.shape("x"));
    Recorder rec(ctx);
    scale(rec, factor, c.device("x"), Y);
    scale(rec, factor, c.device("grad_out"), GX);
    rec.run();
    check_close(c, "out", Y, kPointwiseAtol, kPointwiseRtol);
    check_close(c, "grad_x", GX, kPointwiseAtol, kPointwiseRtol);
  }
  Case c("concat");
  REQUIRE(c.meta_int("dim") == 1);
  Tensor Y = Tensor::empty(ctx, c.shape("out")), GA = Tensor::empty(ctx, c.shape("a")), GB = Tensor::empty(ctx, c.shape("b"));
  Recorder rec(ctx);
  concat_channels(rec, {c.device("a"), c.device("b")}, Y);
  const Tensor GY = c.device("grad_out");
  slice_channels(rec, GY, 0, GA);
  slice_channels(rec, GY, c.shape("a")[1], GB);
  rec.run();
  check_close(c, "out", Y, 0, 0);  // copies are exact
  check_close(c, "grad_a", GA, 0, 0);
  check_close(c, "grad_b", GB, 0, 0);
}

TEST_CASE("The fused weighted BCE, plain BCE and IoU counts agree with PyTorch", "[kernels][pytorch]") {
  Context& ctx = test::context();
  {
    Case c("weighted_bce");
    const Shape& vs = c.shape("V");
    WeightedBce loss(ctx, vs[0], vs[1], vs[2], std::stof(c.file.metadata.at("eps")));
    Tensor V = c.device("V"), P = c.device("p"), L = Tensor::empty(ctx, {1});
    Tensor DV = Tensor::empty(ctx, vs), DP = Tensor::empty(ctx, P.shape());
    Recorder rec(ctx);
    loss.forward_backward(rec, V, P, c.device("t"), L, DV, DP);
    rec.run();
    check_close(c, "out", L, kSumAtol, kSumRtol);
    check_close(c, "grad_V", DV, kSumAtol, kSumRtol);
    check_close(c, "grad_p", DP, kSumAtol, kSumRtol);
  }
  {
    Case c("bce");
    Tensor R = c.device("r"), L = Tensor::empty(ctx, {1}), DR = Tensor::empty(ctx, R.shape());
    Recorder rec(ctx);
    bce(rec, R, c.device("t"), L, DR);
    rec.run();
    check_close(c, "out", L, kSumAtol, kSumRtol);
    check_close(c, "grad_r", DR, kSumAtol, kSumRtol);
  }
  {
    Case c("iou");
    const Shape& ps = c.shape("pred");
    const std::vector<float>& th = c.values("thresholds");
    Tensor counts = Tensor::empty(ctx, {ps[0], 2, int64_t(th.size())});
    Recorder rec(ctx);
    iou_counts(rec, c.device("pred"), c.device("target"), th, counts);
    rec.run();
    const std::vector<float> got = counts.download();
    std::vector<float> inter, uni;
    for (int64_t b = 0; b < ps[0]; ++b)
      for (size_t t = 0; t < th.size(); ++t) {
        inter.push_back(got[size_t(b) * 2 * th.size() + t]);
        uni.push_back(got[size_t(b) * 2 * th.size() + th.size() + t]);
      }
    check_close(c, "intersection", inter, c.values("intersection"), 0, 0);  // counts are exact
    check_close(c, "union", uni, c.values("union"), 0, 0);
  }
}

// The case's "steps" optimizer steps, each on the recorded gradients: grads pairs a gradient
// tensor with the prefix of its per-step tensors ("grad_" -> grad_0, grad_1, ...).
void run_steps(const Case& c, Optimizer& opt, const std::vector<std::pair<Tensor, std::string>>& grads) {
  for (int s = 0; s < c.meta_int("steps"); ++s) {
    for (const auto& [g, prefix] : grads) g.upload(c.values(prefix + std::to_string(s)));
    Recorder rec(test::context());
    opt.step(rec, s + 1);
    rec.run();
  }
}

TEST_CASE("Adam (weight decay, global-norm clipping) and SGD with momentum agree with PyTorch", "[kernels][pytorch]") {
  Context& ctx = test::context();
  {
    Case c("adam");
    OptimizerConfig cfg{OptimizerConfig::Adam, c.meta_float("lr"), c.meta_float("beta1"), c.meta_float("beta2"),
                        c.meta_float("eps"), c.meta_float("weight_decay"), 0.0f};
    Tensor P = c.device("param"), G = Tensor::empty(ctx, P.shape());
    Optimizer opt(ctx, cfg, {{P, G}});
    run_steps(c, opt, {{G, "grad_"}});
    check_close(c, "param_out", P, kPointwiseAtol, kPointwiseRtol);
    check_close(c, "exp_avg_out", opt.slots()[0].m, kPointwiseAtol, kPointwiseRtol);
    check_close(c, "exp_avg_sq_out", opt.slots()[0].v, kPointwiseAtol, kPointwiseRtol);
  }
  {
    Case c("adam_clip");
    OptimizerConfig cfg{OptimizerConfig::Adam, c.meta_float("lr"), c.meta_float("beta1"), c.meta_float("beta2"),
                        c.meta_float("eps"), c.meta_float("weight_decay"), c.meta_float("max_norm")};
    Tensor A = c.device("a"), B = c.device("b"), GA = Tensor::empty(ctx, A.shape()), GB = Tensor::empty(ctx, B.shape());
    Optimizer opt(ctx, cfg, {{A, GA}, {B, GB}});
    run_steps(c, opt, {{GA, "grad_a_"}, {GB, "grad_b_"}});
    check_close(c, "a_out", A, kPointwiseAtol, kPointwiseRtol);
    check_close(c, "b_out", B, kPointwiseAtol, kPointwiseRtol);
  }
  {
    Case c("sgd");
    OptimizerConfig cfg{OptimizerConfig::Sgd, c.meta_float("lr"), c.meta_float("momentum"), 0.0f, 0.0f,
                        c.meta_float("weight_decay"), 0.0f};
    Tensor P = c.device("param"), G = Tensor::empty(ctx, P.shape());
    Optimizer opt(ctx, cfg, {{P, G}});
    run_steps(c, opt, {{G, "grad_"}});
    check_close(c, "param_out", P, kPointwiseAtol, kPointwiseRtol);
    check_close(c, "momentum_out", opt.slots()[0].m, kPointwiseAtol, kPointwiseRtol);
  }
}

TEST_CASE("A conv3d, batch norm, leaky ReLU, max-pool chain agrees with PyTorch end to end", "[kernels][pytorch][conv]") {
  Context& ctx = test::context();
  Case c("chain");
  const Shape& xs = c.shape("x");
  const int k = c.meta_int("conv_kernel");
  Conv conv(ctx, ConvSpec::conv3d(k, 1, c.meta_int("conv_padding")), xs, c.shape("conv_weight")[0]);
  const Shape& hs = conv.output_shape();
  BatchNorm bn(ctx, hs, Act::LeakyRelu, c.meta_float("negative_slope"), c.meta_float("bn_eps"), c.meta_float("bn_momentum"));
  MaxPool pool(ctx, hs, axes(c.meta_int("pool_kernel")));
  REQUIRE(pool.output_shape() == c.shape("out"));
  const int64_t C = hs[1];
  Tensor X = c.device("x"), W = c.device("conv_weight"), Bc = c.device("conv_bias"), G = c.device("bn_weight");
  Tensor Bb = c.device("bn_bias"), RM = Tensor::empty(ctx, {C}), RV = Tensor::empty(ctx, {C});
  Tensor H = Tensor::empty(ctx, hs), A = Tensor::empty(ctx, hs), Y = Tensor::empty(ctx, pool.output_shape());
  Tensor GA = Tensor::empty(ctx, hs), GH = Tensor::empty(ctx, hs), GX = Tensor::empty(ctx, xs);
  Tensor GW = Tensor::empty(ctx, W.shape()), GBc = Tensor::empty(ctx, {C}), GG = Tensor::empty(ctx, {C}), GBb = Tensor::empty(ctx, {C});
  Recorder rec(ctx);
  fill(rec, RM, 0.0f);
  fill(rec, RV, 1.0f);
  conv.forward(rec, X, W, Bc, H);
  bn.forward(rec, H, G, Bb, RM, RV, A, true);
  pool.forward(rec, A, Y);
  pool.backward(rec, c.device("grad_out"), GA);
  bn.backward(rec, H, A, GA, GH, GG, GBb);
  conv.backward_data(rec, GH, W, GX);
  conv.backward_weight(rec, X, GH, GW, GBc);
  rec.run();
  check_close(c, "out", Y, kSumAtol, kSumRtol);
  check_close(c, "grad_x", GX, kSumAtol, kSumRtol);
  check_close(c, "grad_conv_weight", GW, kSumAtol, kSumRtol);
  // A bias before a training-mode batch norm has gradient 0 exactly (the batch mean takes it
  // out): both sides are rounding noise of the size of the other gradients' errors.
  check_close(c, "grad_conv_bias", GBc, 10 * kSumAtol, 0);
  check_close(c, "grad_bn_weight", GG, kSumAtol, kSumRtol);
  check_close(c, "grad_bn_bias", GBb, kSumAtol, kSumRtol);
  check_close(c, "bn_running_mean_out", RM, kSumAtol, kSumRtol);
  check_close(c, "bn_running_var_out", RV, kSumAtol, kSumRtol);
}
