// Every backward pass against central finite differences of its own device forward pass.
// The loss is L = sum(out * gy) for a fixed random gy, summed in double on the CPU from the
// downloaded output; the derivative along one input element is the fourth-order stencil
// (8 (L(h) - L(-h)) - (L(2h) - L(-2h))) / 12h, so truncation error stays far below float32
// rounding noise. A sample of elements of each input (and parameter) is checked, with
// relative error |fd - analytic| / max(|fd|, |analytic|, 0.1 rms(analytic)) below 1e-3.
// Inputs are kept away from kinks (ReLU's 0, ties in a max-pool window, the clamps). For the
// linear copies (scale, add, concat) the analytic gradient is written on the host, so the check
// does not rest on a second kernel.
#include <algorithm>
#include <functional>
#include <numeric>

#include "kernels/activation.hpp"
#include "kernels/batchnorm.hpp"
#include "kernels/conv.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/linear.hpp"
#include "kernels/loss.hpp"
#include "kernels/pool.hpp"
#include "kernels/softmax.hpp"
#include "support.hpp"

using namespace nvs;
using namespace nvs::kernels;

namespace {

constexpr double kMaxRelError = 1e-3;

// An input of the op under test: its values on the host (perturbed one at a time) and on the
// device, and the analytic gradient the backward pass gave for it.
struct Input {
  std::string name;
  std::vector<float> host;
  Tensor device, grad;
};

Input make_input(const std::string& name, const Shape& shape, std::vector<float> values) {
  Input in{name, std::move(values), {}, {}};
  in.device = Tensor::from(test::context(), shape, in.host);
  in.grad = Tensor::empty(test::context(), shape);
  return in;
}

// Runs `forward` (recording into a fresh recorder) and returns sum(out * gy) in double.
double loss(const std::function<void(Recorder&)>& forward, const Tensor& out, const std::vector<float>& gy) {
  Recorder rec(test::context());
  forward(rec);
  rec.run();
  const std::vector<float> y = out.download();
  double l = 0;
  for (size_t i = 0; i < y.size(); ++i) l += double(y[i]) * gy[i];
  return l;
}

// Checks `samples` elements of each input (spread over the tensor, the last one included).
void gradcheck(const std::string& what, std::vector<Input*> inputs, const std::function<void(Recorder&)>& forward,
               const Tensor& out, const std::vector<float>& gy, float h, int samples = 10) {
  for (Input* in : inputs) {
    const std::vector<float> analytic = in->grad.download();
    double rms = 0;
    for (float g : analytic) rms += double(g) * g;
    rms = std::sqrt(rms / double(analytic.size()));
    std::mt19937 rng(uint32_t(in->host.size()));
    std::vector<size_t> idx{in->host.size() - 1};
    for (int s = 1; s < samples && s < int(in->host.size()); ++s) idx.push_back(rng() % in->host.size());
    double worst = 0;
    size_t worst_i = 0;
    double worst_fd = 0;
    for (size_t i : idx) {
      const float x0 = in->host[i];
      auto at = [&](float dx) {
        in->host[i] = x0 + dx;
        in->device.upload(in->host);
        return loss(forward, out, gy);
      };
      const double fd = (8 * (at(h) - at(-h)) - (at(2 * h) - at(-2 * h))) / (12.0 * h);
      in->host[i] = x0;
      in->device.upload(in->host);
      const double a = analytic[i];
      const double err = std::fabs(fd - a) / std::max({std::fabs(fd), std::fabs(a), 0.1 * rms, 1e-30});
      if (err > worst) worst = err, worst_i = i, worst_fd = fd;
    }
    INFO(what << ": d/d" << in->name << "[" << worst_i << "] finite difference " << worst_fd << ", backward "
              << analytic[worst_i] << " (rms " << rms << ")");
    CHECK(worst < kMaxRelError);
  }
}

// Values in [lo, hi] at least `gap` from every point of `avoid`.
std::vector<float> values_away(size_t n, uint32_t seed, float lo, float hi, std::vector<float> avoid, float gap) {
  std::vector<float> v = test::random_values(n, seed, lo, hi);
  std::mt19937 rng(seed + 1);
  std::uniform_real_distribution<float> d(lo, hi);
  for (float& x : v)
    while (std::any_of(avoid.begin(), avoid.end(), [&](float a) { return std::fabs(x - a) < gap; })) x = d(rng);
  return v;
}

void check_conv(const ConvSpec& spec, const Shape& input, int64_t cout, bool bias) {
  Context& ctx = test::context();
  Conv conv(ctx, spec, input, cout);
  const Shape &ys = conv.output_shape(), &ws = conv.weight_shape();
  Input x = make_input("x", input, test::random_values(size_t(shape_numel(input)), 1));
  Input w = make_input("w", ws, test::random_values(size_t(shape_numel(ws)), 2));
  Input b = make_input("bias", {ys[1]}, test::random_values(size_t(ys[1]), 3));
  const std::vector<float> gy = test::random_values(size_t(shape_numel(ys)), 4);
  Tensor Y = Tensor::empty(ctx, ys), GY = Tensor::from(ctx, ys, gy);
  Recorder rec(ctx);
  conv.backward_data(rec, GY, w.device, x.grad);
  conv.backward_weight(rec, x.device, GY, w.grad, bias ? b.grad : Tensor());
  rec.run();
  std::vector<Input*> inputs{&x, &w};
  if (bias) inputs.push_back(&b);
  gradcheck(conv.spec().describe() + " on " + shape_string(input), inputs,
            [&](Recorder& r) { conv.forward(r, x.device, w.device, bias ? b.device : Tensor(), Y); }, Y, gy, 0.05f);
}

}  // namespace

TEST_CASE("Convolution and linear gradients match finite differences", "[kernels][gradcheck][conv]") {
  check_conv(ConvSpec::conv2d(3, 1, 1), {2, 3, 6, 5}, 4, true);
  check_conv(ConvSpec::conv2d(3, 2, 1), {1, 2, 7, 8}, 3, true);
  check_conv(ConvSpec::conv2d(3, 1, 2, 2), {1, 2, 6, 6}, 2, false);
  check_conv(ConvSpec::conv3d(4, 1, 2), {1, 2, 4, 5, 3}, 3, true);
  check_conv(ConvSpec::conv3d(3, 1, 1), {2, 2, 3, 4, 3}, 2, true);
  check_conv(ConvSpec::conv_transpose3d(4, 2, 1), {1, 3, 2, 3, 2}, 2, true);
  check_conv(ConvSpec::conv_transpose3d(1), {2, 4, 2, 2, 3}, 1, true);
  check_conv(ConvSpec::conv_transpose3d(3, 2, 1, 1), {1, 2, 2, 3, 2}, 2, false);
  check_conv(ConvSpec::conv_transpose3d(4, 2, 1), {1, 8, 2, 2, 2}, 2, true);  // forward as a scatter and col2im
  check_conv(ConvSpec::conv3d(4, 2, 1), {1, 2, 4, 4, 4}, 16, true);           // backward-data as a scatter

  Context& ctx = test::context();
  Linear lin(ctx, 3, 11, 5);
  Input x = make_input("x", {3, 11}, test::random_values(33, 5)), w = make_input("w", {5, 11}, test::random_values(55, 6));
  Input b = make_input("bias", {5}, test::random_values(5, 7));
  const std::vector<float> gy = test::random_values(15, 8);
  Tensor Y = Tensor::empty(ctx, {3, 5}), GY = Tensor::from(ctx, {3, 5}, gy);
  Recorder rec(ctx);
  lin.backward_data(rec, GY, w.device, x.grad);
  lin.backward_weight(rec, x.device, GY, w.grad, b.grad);
  rec.run();
  gradcheck("linear 11 -> 5", {&x, &w, &b}, [&](Recorder& r) { lin.forward(r, x.device, w.device, b.device, Y); }, Y, gy, 0.05f);
}

TEST_CASE("Batch norm gradients (training and eval, fused activation) match finite differences", "[kernels][gradcheck]") {
  // ELU is the fused activation here because it is smooth enough at 0 for the stencil; the
  // kinked ones are checked on their own below, and fused against PyTorch (the chain).
  Context& ctx = test::context();
  // In training mode one input moves every output (through the batch statistics), so float32
  // noise calls for a wider step; in eval mode a narrow one keeps ELU's kink out of the stencil.
  struct Case {
    Shape shape;
    Act act;
    bool training;
    float h;
  };
  for (const Case& c : {Case{{4, 3, 3, 5}, Act::Identity, true, 3e-2f}, Case{{2, 2, 3, 2, 4}, Act::Elu, true, 3e-2f},
                        Case{{3, 3, 2, 5}, Act::Elu, false, 1e-2f}})
  for (BnPlan plan : {BnPlan::Split, BnPlan::PerChannel}) {
    const int64_t C = c.shape[1];
    BatchNorm bn(ctx, c.shape, c.act, act_default_param(c.act), 1e-5f, 0.1f, plan);
    Input x = make_input("x", c.shape, test::random_values(size_t(shape_numel(c.shape)), 1, -2, 2));
    Input g = make_input("gamma", {C}, test::random_values(size_t(C), 2, 0.5, 1.5));
    Input b = make_input("beta", {C}, test::random_values(size_t(C), 3));
    Tensor RM = Tensor::from(ctx, {C}, test::random_values(size_t(C), 4)), RV = Tensor::from(ctx, {C}, test::random_values(size_t(C), 5, 0.5, 2));
    const std::vector<float> gy = test::random_values(size_t(shape_numel(c.shape)), 6);
    Tensor Y = Tensor::empty(ctx, c.shape), GY = Tensor::from(ctx, c.shape, gy);
    // Eval mode reads the running statistics, which training-mode forwards would move.
    const std::vector<float> rm = RM.download(), rv = RV.download();
    auto forward = [&](Recorder& r) {
      if (!c.training) RM.upload(rm), RV.upload(rv);
      bn.forward(r, x.device, g.device, b.device, RM, RV, Y, c.training);
    };
    Recorder rec(ctx);
    forward(rec);
    bn.backward(rec, x.device, Y, GY, x.grad, g.grad, b.grad);
    rec.run();
    gradcheck(std::string("batchnorm ") + shape_string(c.shape) + " " + act_name(c.act) + (c.training ? " train" : " eval") +
                  (plan == BnPlan::Split ? ", split" : ", per channel"),
              {&x, &g, &b}, forward, Y, gy, c.h);
  }
}

TEST_CASE("Activation, clamp, scale, add, softmax and concat gradients match finite differences", "[kernels][gradcheck]") {
  Context& ctx = test::context();
  const float h = 1e-2f;
  for (Act a : {Act::Relu, Act::LeakyRelu, Act::Elu, Act::Sigmoid, Act::Clamp01}) {
    const int64_t n = 301;
    Input x = make_input("x", {n}, values_away(size_t(n), 1, -2, 2, {0.0f, 1.0f}, 3 * h));
    const std::vector<float> gy = test::random_values(size_t(n), 2);
    Tensor Y = Tensor::empty(ctx, {n}), GY = Tensor::from(ctx, {n}, gy);
    const float param = act_default_param(a);
    Recorder rec(ctx);
    activation_forward(rec, a, x.device, Y, param);
    activation_backward(rec, a, a == Act::Clamp01 ? x.device : Y, GY, x.grad, param);
    rec.run();
    gradcheck(act_name(a), {&x}, [&](Recorder& r) { activation_forward(r, a, x.device, Y, param); }, Y, gy, h, 20);
  }
  {
    Input x = make_input("x", {40}, test::random_values(40, 3));
    const std::vector<float> gy = test::random_values(40, 4);
    Tensor Y = Tensor::empty(ctx, {40}), GY = Tensor::from(ctx, {40}, gy);
    Recorder rec(ctx);
    scale(rec, -0.7f, GY, x.grad);  // the backward of a scale is the same scale of gy
    rec.run();
    gradcheck("scale", {&x}, [&](Recorder& r) { scale(r, -0.7f, x.device, Y); }, Y, gy, 0.05f);
  }
  for (int axis : {0, 1, 2}) {
    const Shape s{3, 4, 5};
    Input x = make_input("x", s, test::random_values(60, 5, -3, 3));
    const std::vector<float> gy = test::random_values(60, 6);
    Tensor Y = Tensor::empty(ctx, s), GY = Tensor::from(ctx, s, gy);
    Recorder rec(ctx);
    softmax_forward(rec, x.device, Y, axis);
    softmax_backward(rec, Y, GY, x.grad, axis);
    rec.run();
    gradcheck("softmax axis " + std::to_string(axis), {&x}, [&](Recorder& r) { softmax_forward(r, x.device, Y, axis); }, Y, gy, h);
  }
  {
    Input a = make_input("a", {3, 7}, test::random_values(21, 10)), b = make_input("b", {3, 7}, test::random_values(21, 11));
    const std::vector<float> gy = test::random_values(21, 12);
    Tensor Y = Tensor::empty(ctx, {3, 7});
    a.grad.upload(gy);  // the backward of a sum (a skip connection) passes gy to both
    b.grad.upload(gy);
    gradcheck("add", {&a, &b}, [&](Recorder& r) { add(r, a.device, b.device, Y); }, Y, gy, 0.05f);
  }
  {
    Input a = make_input("a", {2, 3, 4}, test::random_values(24, 7)), b = make_input("b", {2, 2, 4}, test::random_values(16, 8));
    const std::vector<float> gy = test::random_values(40, 9);
    Tensor Y = Tensor::empty(ctx, {2, 5, 4}), GY = Tensor::from(ctx, {2, 5, 4}, gy);
    Recorder rec(ctx);
    slice_channels(rec, GY, 0, a.grad);  // the backward of a concatenation is its slices, as the decoder takes them
    slice_channels(rec, GY, 3, b.grad);
    rec.run();
    gradcheck("concat", {&a, &b}, [&](Recorder& r) { concat_channels(r, {a.device, b.device}, Y); }, Y, gy, 0.05f);
  }
}

TEST_CASE("Max-pool gradients match finite differences", "[kernels][gradcheck]") {
  Context& ctx = test::context();
  struct Case {
    Shape shape;
    int k, s, p;
  };
  for (const Case& c : {Case{{2, 2, 7, 6}, 2, 2, 1}, Case{{1, 3, 7, 7}, 3, 2, 0}, Case{{2, 2, 4, 5, 4}, 2, 2, 0}}) {
    MaxPool pool(ctx, c.shape, {c.k, c.k, c.k}, {c.s, c.s, c.s}, {c.p, c.p, c.p});
    // A shuffled ramp with steps of 0.1: no two values in a window within 4h of each other.
    const size_t n = size_t(shape_numel(c.shape));
    std::vector<float> v(n);
    std::iota(v.begin(), v.end(), 0.0f);
    std::shuffle(v.begin(), v.end(), std::mt19937(3));
    for (float& e : v) e = e * 0.1f - float(n) * 0.05f;
    Input x = make_input("x", c.shape, v);
    const Shape& ys = pool.output_shape();
    const std::vector<float> gy = test::random_values(size_t(shape_numel(ys)), 4);
    Tensor Y = Tensor::empty(ctx, ys), GY = Tensor::from(ctx, ys, gy);
    Recorder rec(ctx);
    pool.forward(rec, x.device, Y);
    pool.backward(rec, GY, x.grad);
    rec.run();
    gradcheck("maxpool " + shape_string(c.shape) + " k" + std::to_string(c.k) + " s" + std::to_string(c.s) + " p" + std::to_string(c.p),
              {&x}, [&](Recorder& r) { pool.forward(r, x.device, Y); }, Y, gy, 0.01f, 30);
  }
}

TEST_CASE("Weighted BCE and BCE gradients match finite differences", "[kernels][gradcheck]") {
  Context& ctx = test::context();
  {
    // r = sum_k p_k V_k stays in [0.2, 0.8], far from the clamps; targets near 0 or 1.
    const int64_t B = 2, K = 3, N = 8;
    WeightedBce loss(ctx, B, K, N);
    Input V = make_input("V", {B, K, N}, test::random_values(size_t(B * K * N), 1, 0.2f, 0.8f));
    std::vector<float> p = test::random_values(size_t(B * K), 2, 0.2f, 1.0f);
    for (int64_t b = 0; b < B; ++b) {
      const float sum = std::accumulate(p.begin() + b * K, p.begin() + (b + 1) * K, 0.0f);
      for (int64_t k = 0; k < K; ++k) p[size_t(b * K + k)] /= sum;
    }
    Input P = make_input("p", {B, K}, p);
    Tensor T = Tensor::from(ctx, {B, N}, values_away(size_t(B * N), 3, 0, 1, {0.5f}, 0.4f));
    Tensor L = Tensor::empty(ctx, {1});
    Recorder rec(ctx);
    loss.forward_backward(rec, V.device, P.device, T, L, V.grad, P.grad);
    rec.run();
    gradcheck("weighted_bce", {&V, &P}, [&](Recorder& r) { loss.forward_backward(r, V.device, P.device, T, L, Tensor(), Tensor()); },
              L, {1.0f}, 2e-2f, 20);
  }
  {
    const int64_t n = 20;
    Input R = make_input("r", {n}, test::random_values(size_t(n), 4, 0.2f, 0.8f));
    Tensor T = Tensor::from(ctx, {n}, values_away(size_t(n), 5, 0, 1, {0.5f}, 0.4f)), L = Tensor::empty(ctx, {1});
    Recorder rec(ctx);
    bce(rec, R.device, T, L, R.grad);
    rec.run();
    gradcheck("bce", {&R}, [&](Recorder& r) { bce(r, R.device, T, L, Tensor()); }, L, {1.0f}, 2e-2f, 20);
  }
}
