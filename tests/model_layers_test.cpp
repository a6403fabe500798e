// The model's layers against torch.nn modules: tests/reference/modules/*.safetensors, written
// by tests/reference/make_model_reference.py. Each layer's parameters are loaded from the
// module's state_dict by the names collect() gives them, which must be exactly PyTorch's keys;
// then forward, dL/dx, dL/dparam and the updated buffers are compared element by element,
// |engine - torch| <= atol + rtol |torch|, atol 1e-5 and rtol 1e-4 (sums of a few hundred
// float32 terms, as kernels_pytorch_test.cpp; max-pooling exact). Then what PyTorch does not
// pin down: gradients accumulating over two uses, running statistics feeding eval mode,
// initialisation statistics and determinism, and errors for bad shapes.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>

#include "engine/error.hpp"
#include "engine/safetensors.hpp"
#include "model_reference.hpp"
#include "support.hpp"
#include "trainer/model/activation.hpp"
#include "trainer/model/batchnorm.hpp"
#include "trainer/model/conv.hpp"
#include "trainer/model/init.hpp"
#include "trainer/model/linear.hpp"
#include "trainer/model/pool.hpp"
#include "trainer/model/sequential.hpp"

using namespace nvs;
using namespace nvs::model;
using namespace nvs::test;
using kernels::Act;
using kernels::ConvSpec;
using Catch::Matchers::Contains;

namespace {

std::vector<float> values_of(const Parameter& p) { return p.value.download(); }

}  // namespace

TEST_CASE("Conv, transposed conv and linear layers match torch.nn modules", "[layers][pytorch][conv]") {
  Context& ctx = test::context();
  {
    Reference r("conv2d");
    Conv layer(ctx, r.shape("x"), ConvSpec::conv2d(3, 1, 1), 5);
    check_module(r, layer);
  }
  {
    Reference r("conv3d");
    Conv layer(ctx, r.shape("x"), ConvSpec::conv3d(3, 1, 1), 4);
    check_module(r, layer);
  }
  {
    Reference r("conv_transpose3d");
    Conv layer(ctx, r.shape("x"), ConvSpec::conv_transpose3d(4, 2, 1), 3, /*bias=*/false);
    check_module(r, layer);
  }
  {
    Reference r("linear");
    Linear layer(ctx, r.shape("x"), 3);
    check_module(r, layer);
  }
}

TEST_CASE("A convolution whose batch is over the binding limit runs in chunks, with the same results", "[layers][pytorch][conv]") {
  Context& ctx = test::context();
  for (const char* name : {"conv3d", "conv_transpose3d"}) {
    Reference r(name);
    const bool transposed = std::string(name) == "conv_transpose3d";
    // A limit of one byte: every sample is a chunk of its own.
    Conv layer(ctx, r.shape("x"), transposed ? ConvSpec::conv_transpose3d(4, 2, 1) : ConvSpec::conv3d(3, 1, 1), transposed ? 3 : 4,
               /*bias=*/!transposed, /*input_grad=*/true, /*binding_limit=*/1);
    REQUIRE(r.shape("x")[0] > 1);
    CHECK(layer.chunks() == r.shape("x")[0]);
    check_module(r, layer);
  }
}

TEST_CASE("Batch norm with a fused activation matches BatchNorm + LeakyReLU / ELU in train and eval mode", "[layers][pytorch]") {
  Context& ctx = test::context();
  for (const char* mode : {"train", "eval"}) {
    {
      Reference r(std::string("batchnorm3d_leaky_") + mode);
      Sequential seq(ctx, r.shape("x"));  // nn.Sequential(BatchNorm3d, LeakyReLU): keys "0.*"
      seq.add<BatchNorm>(Act::LeakyRelu, 0.2f);
      check_module(r, seq);
    }
    {
      Reference r(std::string("batchnorm2d_elu_") + mode);
      Sequential seq(ctx, r.shape("x"));
      seq.add<BatchNorm>(Act::Elu);
      check_module(r, seq);
    }
  }
}

TEST_CASE("Max-pool and standalone activation layers match torch.nn modules", "[layers][pytorch]") {
  Context& ctx = test::context();
  {
    Reference r("maxpool2d");
    MaxPool layer(ctx, r.shape("x"), 3);
    check_module(r, layer, 1, 0, 0);  // a max is exact
  }
  {
    Reference r("maxpool3d");
    MaxPool layer(ctx, r.shape("x"), 2);
    check_module(r, layer, 1, 0, 0);
  }
  const std::pair<const char*, Act> acts[] = {
      {"relu", Act::Relu}, {"leaky_relu", Act::LeakyRelu}, {"elu", Act::Elu}, {"sigmoid", Act::Sigmoid}, {"hardtanh01", Act::Clamp01}};
  for (auto [name, act] : acts) {
    Reference r(name);
    Activation layer(ctx, r.shape("x"), act);
    check_module(r, layer, 1, 1e-6, 1e-5);  // one expression per element
  }
}

TEST_CASE("A Sequential of nested blocks matches nn.Sequential, state_dict names included", "[layers][pytorch][conv]") {
  Context& ctx = test::context();
  Reference r("sequential");
  Sequential seq(ctx, r.shape("x"));
  auto& down = seq.add<Sequential>();  // "0": Conv3d, BatchNorm3d + LeakyReLU (indices 1, 2), MaxPool3d "3"
  down.add<Conv>(ConvSpec::conv3d(3, 1, 1), 4);
  down.add<BatchNorm>(Act::LeakyRelu);
  down.add<MaxPool>(2);
  auto& up = seq.add<Sequential>();  // "1": ConvTranspose3d, BatchNorm3d + ReLU
  up.add<Conv>(ConvSpec::conv_transpose3d(4, 2, 1), 2, /*bias=*/false);
  up.add<BatchNorm>(Act::Relu);
  seq.add<Conv>(ConvSpec::conv3d(1), 1);  // "2"
  seq.add<Activation>(Act::Sigmoid);      // "3"
  CHECK(seq.name(3) == "3");
  CHECK(down.name(2) == "3");
  check_module(r, seq);
}

TEST_CASE("Two uses of a layer in one step add up their parameter gradients", "[layers][conv]") {
  Context& ctx = test::context();
  {
    Reference r("conv2d");
    Conv layer(ctx, r.shape("x"), ConvSpec::conv2d(3, 1, 1), 5);
    check_module(r, layer, 2);
  }
  {
    Reference r("linear");
    Linear layer(ctx, r.shape("x"), 3);
    check_module(r, layer, 2);
  }
  {
    Reference r("batchnorm3d_leaky_train");
    Sequential seq(ctx, r.shape("x"));
    seq.add<BatchNorm>(Act::LeakyRelu);
    check_module(r, seq, 2);
  }
}

TEST_CASE("Batch norm's running statistics move in training and normalise in eval mode", "[layers]") {
  Context& ctx = test::context();
  Reference r("batchnorm3d_leaky_train");
  const Shape& xs = r.shape("x");
  BatchNorm bn(ctx, xs, Act::LeakyRelu);
  Collected c = collect(bn, "0.");  // the reference is nn.Sequential(BatchNorm3d, LeakyReLU)
  load_state(r, c);
  Tensor x = r.device("x");
  Recorder rec(ctx);
  bn.forward(rec, x);
  rec.run();
  const std::vector<float> mean = values_of(bn.running_mean()), var = values_of(bn.running_var());
  CHECK(compare(mean, r.values("state_out.0.running_mean"), kAtol, kRtol).ok);
  CHECK(compare(var, r.values("state_out.0.running_var"), kAtol, kRtol).ok);
  CHECK(bn.num_batches_tracked().value == 1);

  bn.set_training(false);
  const Tensor& y = bn.forward(rec, x);
  rec.run();
  CHECK(values_of(bn.running_mean()) == mean);  // eval mode leaves them alone, bit for bit
  CHECK(values_of(bn.running_var()) == var);
  CHECK(bn.num_batches_tracked().value == 1);
  // y = leaky_relu(w (x - running_mean) / sqrt(running_var + eps) + b), on the host.
  const std::vector<float>&xv = r.values("x"), &w = r.values("state.0.weight"), &b = r.values("state.0.bias");
  const int64_t C = xs[1], S = shape_numel(xs) / (xs[0] * C);
  std::vector<float> want(xv.size());
  for (size_t i = 0; i < xv.size(); ++i) {
    const size_t ch = size_t((int64_t(i) / S) % C);
    const float v = w[ch] * (xv[i] - mean[ch]) / std::sqrt(var[ch] + 1e-5f) + b[ch];
    want[i] = v > 0 ? v : 0.2f * v;
  }
  const Closeness k = compare(y.download(), want, 1e-6, 1e-5);
  std::printf("batch norm eval with the trained running stats: max |engine - host| %.1e\n", k.max_diff);
  CHECK(k.ok);
}

TEST_CASE("Initialisation follows Pix2Vox's rules and depends only on seed and name", "[layers]") {
  Context& ctx = test::context();
  Sequential net(ctx, {1, 64, 3, 3, 3});
  net.add<Conv>(ConvSpec::conv3d(3, 1, 1), 64);             // fan_in 64 * 27 = 1728, 110592 weights
  net.add<Conv>(ConvSpec::conv3d(3, 1, 1), 64);             // same shape: must differ from "0"
  net.add<Conv>(ConvSpec::conv_transpose3d(4, 2, 1), 16, false);  // Cin x Cout x 4^3: fan_in 16 * 64 = 1024
  net.add<BatchNorm>(Act::Relu);
  Linear fc(ctx, {2, 256}, 512);
  Collected c = collect(net), cf = collect(fc);
  c.params.insert(c.params.end(), cf.params.begin(), cf.params.end());
  Recorder rec(ctx);
  initialize(rec, c.params, 7);
  initialize(rec, c.buffers, 7);
  rec.run();

  auto moments = [](const std::vector<float>& v) {
    double s = 0, s2 = 0;
    for (float f : v) s += f, s2 += double(f) * f;
    const double mean = s / double(v.size());
    return std::pair{mean, std::sqrt(s2 / double(v.size()) - mean * mean)};
  };
  const std::pair<Parameter*, double> normals[] = {{c.params[0], std::sqrt(2.0 / 1728)},
                                                   {c.params[2], std::sqrt(2.0 / 1728)},
                                                   {c.params[4], std::sqrt(2.0 / 1024)},
                                                   {&fc.weight(), 0.01}};
  for (auto [p, want] : normals) {
    const std::vector<float> v = values_of(*p);
    auto [mean, sd] = moments(v);
    std::printf("init %-9s %zu values: std %.5f (expected %.5f, %+.2f%%), mean %+.1e\n", p->name.c_str(), v.size(), sd, want,
                100 * (sd / want - 1), mean);
    INFO(p->name);
    CHECK(std::fabs(sd / want - 1) < 0.02);  // the estimate's own error is ~0.3% at these sizes
    CHECK(std::fabs(mean) < 5 * want / std::sqrt(double(v.size())));
  }
  auto all = [](const Parameter& p, float v) {
    const std::vector<float> d = values_of(p);
    return std::all_of(d.begin(), d.end(), [v](float f) { return f == v; });
  };
  CHECK(all(*c.params[1], 0.0f));  // conv biases
  CHECK(all(fc.bias(), 0.0f));
  CHECK(c.params[4]->name == "2.weight");  // the transposed conv has no bias here
  CHECK(c.params[5]->name == "3.weight");
  CHECK(all(*c.params[5], 1.0f));  // batch norm weight, bias, running mean and var
  CHECK(all(*c.params[6], 0.0f));
  CHECK(all(*c.buffers[0], 0.0f));
  CHECK(all(*c.buffers[1], 1.0f));
  CHECK(values_of(*c.params[0]) != values_of(*c.params[2]));  // each name its own stream

  const std::vector<float> first = values_of(*c.params[0]);
  initialize(rec, c.params, 7);
  rec.run();
  CHECK(values_of(*c.params[0]) == first);  // same seed, same bits
  initialize(rec, c.params, 8);
  rec.run();
  CHECK(values_of(*c.params[0]) != first);
}

TEST_CASE("Bad shapes give one-line errors naming the layer and the shapes", "[layers][conv]") {
  Context& ctx = test::context();
  auto one_line = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find('\n') == std::string::npos);
      throw;
    }
  };
  Conv conv(ctx, {2, 3, 9, 7}, ConvSpec::conv2d(3, 1, 1), 5);
  Recorder rec(ctx);
  Tensor wrong = Tensor::empty(ctx, {2, 4, 9, 7});
  CHECK_THROWS_WITH(one_line([&] { conv.forward(rec, wrong); }),
                    Contains("Conv2d(3, 5, k3 s1 p1 d1) on 2x3x9x7 forward: input is 2x4x9x7, expected 2x3x9x7"));
  CHECK_THROWS_WITH(one_line([&] { conv.backward(rec, Tensor::empty(ctx, {2, 5, 9, 7})); }), Contains("no forward recorded"));
  CHECK_THROWS_WITH(one_line([&] { Conv(ctx, {2, 3, 9, 7}, ConvSpec::conv3d(3), 4); }), Contains("Conv3d") && Contains("2x3x9x7"));
  CHECK_THROWS_WITH(one_line([&] { Conv(ctx, {1, 2, 2, 2}, ConvSpec::conv2d(3), 4); }), Contains("Conv2d") && Contains("1x2x2x2"));
  CHECK_THROWS_WITH(one_line([&] { Linear(ctx, {2, 3, 4}, 5); }), Contains("Linear") && Contains("2x3x4"));
  Linear fc(ctx, {2, 8}, 4);
  CHECK_THROWS_WITH(one_line([&] { fc.forward(rec, Tensor::empty(ctx, {3, 8})); }), Contains("Linear(8, 4) on 2x8 forward: input is 3x8"));
  CHECK_THROWS_WITH(one_line([&] { BatchNorm(ctx, {2, 4, 3, 3, 3}, Act::Sigmoid); }), Contains("BatchNorm3d") && Contains("sigmoid"));
  CHECK_THROWS_WITH(one_line([&] { BatchNorm(ctx, {2, 4}); }), Contains("BatchNorm") && Contains("2x4"));
  CHECK_THROWS_WITH(one_line([&] { MaxPool(ctx, {1, 2, 3, 3, 3}, 4); }), Contains("MaxPool3d") && Contains("1x2x3x3x3"));
  CHECK_THROWS_WITH(one_line([&] { MaxPool(ctx, {2, 3}, 2); }), Contains("MaxPool") && Contains("2x3"));
  CHECK_THROWS_WITH(one_line([&] { Activation(ctx, {2, 3}, Act::Identity); }), Contains("Activation"));

  Sequential seq(ctx, {2, 3, 9, 7});
  seq.add<Activation>(Act::Relu);
  seq.add<Conv>(ConvSpec::conv2d(3, 1, 1), 5, true, /*input_grad=*/false);
  CHECK_THROWS_WITH(one_line([&] { seq.add_named<Activation>("1", Act::Relu); }), Contains("two children named '1'"));
  CHECK_THROWS_WITH(one_line([&] { seq.forward(rec, wrong); }), Contains("Activation relu on 2x3x9x7 forward: input is 2x4x9x7"));
  Tensor x = Tensor::empty(ctx, {2, 3, 9, 7});
  seq.forward(rec, x);
  CHECK_THROWS_WITH(one_line([&] { seq.backward(rec, Tensor::empty(ctx, {2, 5, 9, 7})); }),
                    Contains("child '1' (Conv2d(3, 5, k3 s1 p1 d1) on 2x3x9x7) was built without an input gradient"));
}
