// Convolutions on the device against the im2col + Eigen reference: forward, backward-data and
// backward-weight (with bias) for every stride / padding / dilation the model uses and odd
// ones, both GEMM variants, batch 1, batches past a tile and batches the texel variant
// interleaves.
#include <array>

#include "engine/error.hpp"
#include "kernels/conv.hpp"
#include "kernels/loss.hpp"
#include "kernels/reference.hpp"
#include "support.hpp"

using namespace nvs;
using kernels::Conv;
using kernels::ConvSpec;
using kernels::GemmVariant;

namespace {

// `values` in a tensor of `shape` that is a view `offset` elements into a larger buffer.
Tensor view_at(Context& ctx, const Shape& shape, const std::vector<float>& values, int64_t offset) {
  std::vector<float> padded(size_t(offset), 7.0f);
  padded.insert(padded.end(), values.begin(), values.end());
  padded.resize(padded.size() + 3, 7.0f);
  return Tensor::from(ctx, {int64_t(padded.size())}, padded).slice(offset, offset + shape_numel(shape)).reshape(shape);
}

void check_conv(const ConvSpec& spec, const Shape& input, int64_t cout, bool bias, GemmVariant v, int64_t offset = 0) {
  Context& ctx = test::context();
  Conv conv(ctx, spec, input, cout, v);
  const Shape &ys = conv.output_shape(), &ws = conv.weight_shape();
  const int64_t bias_n = ys[1];
  auto x = test::random_values(size_t(shape_numel(input)), 11), w = test::random_values(size_t(shape_numel(ws)), 12);
  auto b = test::random_values(size_t(bias_n), 13), gy = test::random_values(size_t(shape_numel(ys)), 14);
  Tensor X = view_at(ctx, input, x, offset), W = view_at(ctx, ws, w, offset), B = view_at(ctx, {bias_n}, b, offset);
  Tensor GY = view_at(ctx, ys, gy, offset), Y = view_at(ctx, ys, std::vector<float>(size_t(shape_numel(ys))), offset);
  Tensor GX = view_at(ctx, input, std::vector<float>(x.size()), offset);
  Tensor GW = view_at(ctx, ws, std::vector<float>(w.size()), offset), GB = view_at(ctx, {bias_n}, std::vector<float>(b.size()), offset);
  Recorder rec(ctx);
  conv.forward(rec, X, W, bias ? B : Tensor(), Y);
  conv.backward_data(rec, GY, W, GX);
  conv.backward_weight(rec, X, GY, GW, bias ? GB : Tensor());
  rec.run();

  std::vector<float> y(size_t(shape_numel(ys))), gx(x.size()), gw(w.size()), gb(b.size());
  std::span<const float> bspan = bias ? std::span<const float>(b) : std::span<const float>();
  ref::conv_forward(conv, x, w, bspan, y);
  ref::conv_backward_data(conv, gy, w, gx);
  ref::conv_backward_weight(conv, x, gy, gw, gb);
  INFO(spec.describe() << " on " << shape_string(input) << " -> " << cout << (bias ? " bias " : " ")
                       << kernels::gemm_variant_name(v) << " offset " << offset);
  const double tol = 2e-6 * std::sqrt(double(conv.flops() / double(shape_numel(ys)))) + 1e-5;
  CHECK(test::max_scaled_error(Y.download(), y) < tol);
  CHECK(test::max_scaled_error(GX.download(), gx) < tol * 4);
  CHECK(test::max_scaled_error(GW.download(), gw) < tol * 8);
  if (bias) CHECK(test::max_scaled_error(GB.download(), gb) < 1e-5);
}

struct Case {
  ConvSpec spec;
  Shape input;
  int64_t cout;
  bool bias;
};

const Case kCases[] = {
    {ConvSpec::conv2d(3, 1, 1), {2, 3, 9, 7}, 5, true},       // trunk
    {ConvSpec::conv2d(3, 1, 0), {1, 4, 10, 12}, 6, false},    // encoder k3
    {ConvSpec::conv2d(1), {3, 8, 5, 5}, 4, true},             // encoder k1
    {ConvSpec::conv2d(3, 2, 1), {2, 4, 9, 8}, 6, true},       // strided head
    {ConvSpec::conv2d(3, 1, 2, 2), {1, 3, 10, 10}, 4, false}, // dilated
    {ConvSpec::conv2d(5, 3, 2), {2, 2, 11, 13}, 3, true},
    {ConvSpec::conv2d(3, 1, 1), {1, 37, 20, 20}, 130, true},  // past a 128 x 128 tile both ways
    {ConvSpec::conv3d(3, 1, 1), {2, 3, 6, 5, 7}, 4, true},    // fusion
    {ConvSpec::conv3d(4, 1, 2), {1, 2, 8, 8, 8}, 3, true},    // refiner
    {ConvSpec::conv3d(3, 2, 1), {2, 3, 5, 6, 7}, 2, false},
    {ConvSpec::conv_transpose3d(4, 2, 1), {2, 4, 3, 3, 3}, 3, false},  // decoder
    {ConvSpec::conv_transpose3d(4, 2, 1), {1, 5, 4, 4, 4}, 6, true},   // refiner up path
    {ConvSpec::conv_transpose3d(1), {2, 8, 4, 4, 4}, 1, true},         // decoder 8 -> 1
    {ConvSpec::conv_transpose3d(3, 2, 1, 1), {1, 3, 3, 4, 2}, 2, true},
    {ConvSpec::conv_transpose3d(3, 3, 0), {1, 2, 2, 3, 2}, 2, false},
    // Batches the texel variant interleaves (four samples a texel; 11 pads to 12).
    {ConvSpec::conv2d(3, 1, 1), {11, 3, 9, 7}, 5, true},               // trunk over 11 views
    {ConvSpec::conv3d(3, 1, 1), {4, 3, 6, 5, 7}, 4, true},              // fusion
    {ConvSpec::conv3d(4, 1, 2), {8, 2, 5, 5, 5}, 3, true},              // refiner
    {ConvSpec::conv3d(3, 2, 1), {4, 3, 5, 6, 7}, 2, false},
    {ConvSpec::conv_transpose3d(4, 2, 1), {8, 4, 3, 3, 3}, 3, false},  // decoder
    {ConvSpec::conv_transpose3d(1), {12, 8, 4, 4, 4}, 1, true},         // decoder 8 -> 1
    {ConvSpec::conv_transpose3d(4, 2, 1), {8, 24, 2, 2, 2}, 20, true},  // decoder from 2^3: 96-column rows
    // Strided backward-data as a scatter and col2im (few samples against many channels).
    {ConvSpec::conv_transpose3d(4, 2, 1), {4, 32, 2, 2, 2}, 6, true},   // interleaved
    {ConvSpec::conv_transpose3d(4, 2, 1), {1, 8, 2, 2, 2}, 6, true},
    {ConvSpec::conv_transpose3d(3, 2, 1, 1), {2, 40, 2, 3, 2}, 3, false},  // M = 3 x 27: the texel variant gathers A
    {ConvSpec::conv3d(4, 2, 1), {1, 2, 4, 4, 4}, 16, true},
    // A few columns and a long K (lanes along K, gemm_texel.glsl's LANES_K), as the paper
    // decoder's first layer at batch 1: the scatter's A stored K x M (K = 1030 input channels),
    // and a backward-data whose A is M x K (K = 17 x 64 taps).
    {ConvSpec::conv_transpose3d(4, 2, 1), {1, 1030, 2, 2, 2}, 2, true},
    {ConvSpec::conv_transpose3d(4, 2, 1), {1, 20, 2, 2, 2}, 17, true},
    {ConvSpec::conv2d(3, 2, 1), {1, 4, 8, 8}, 300, true},  // a scatter's A stored K x M, K = 300 (lanes along K from 256)
    // Stride 1 with few input channels against many outputs, as the paper's first layer: a
    // scatter, gy read where it lies at batch 1 on a grid of whole texels, laid out otherwise.
    {ConvSpec::conv2d(3, 1, 1), {1, 3, 12, 12}, 64, true},
    {ConvSpec::conv2d(3, 1, 1), {2, 3, 12, 12}, 64, true},
    {ConvSpec::conv2d(3, 1, 1), {1, 3, 11, 9}, 64, false},
    // Pointwise on grids of whole texels: x and gy read where they lie (conv.cpp's
    // plan_pointwise()), channels that are not whole texels, a batch past a block's columns.
    // (The weight pass: gy copied to x's sample stride, x to gy's, neither.)
    {ConvSpec::conv2d(1), {3, 6, 4, 6}, 5, true},
    {ConvSpec::conv3d(1), {5, 3, 2, 2, 2}, 70, false},
    {ConvSpec::conv2d(1), {4, 6, 2, 6}, 6, true},
    {ConvSpec::conv2d(1), {1, 37, 8, 8}, 9, true},
    // Forwards whose column groups are stored as vec4s (rows of outputs of whole texels, not
    // interleaved), through x's layout here and by output points in 1x3x12x12 -> 64 above.
    {ConvSpec::conv2d(3, 1, 1), {2, 5, 6, 8}, 7, true},
    // Products of 33-64 columns and many rows (texel_block()'s 64-column block): batch 1 on a
    // 7^2 grid, a scatter from 4^3.
    {ConvSpec::conv2d(3, 1, 1), {1, 8, 7, 7}, 20, true},
    {ConvSpec::conv_transpose3d(4, 2, 1), {1, 6, 4, 4, 4}, 5, true},
};

}  // namespace

TEST_CASE("Convolutions match the CPU reference in all three passes", "[kernels][conv]") {
  for (auto v : {GemmVariant::Texel, GemmVariant::Tiled})
    for (const Case& c : kCases) check_conv(c.spec, c.input, c.cout, c.bias, v);
}

TEST_CASE("Convolutions read and write views at any offset", "[kernels][conv]") {
  // A weight that is the GEMM's A as it is (1 x 1, or a scatter's transposed A) is read in
  // place when aligned and copied when not; gathered ones (3 x 3) are read through the table
  // either way. So are a pointwise pass's x and gy.
  for (auto v : {GemmVariant::Texel, GemmVariant::Tiled})
    for (int64_t offset : {1, 4, 6}) {
      check_conv(ConvSpec::conv2d(1), {3, 8, 5, 5}, 4, true, v, offset);
      check_conv(ConvSpec::conv3d(3, 1, 1), {2, 3, 6, 5, 7}, 4, true, v, offset);
      check_conv(ConvSpec::conv_transpose3d(4, 2, 1), {1, 5, 4, 4, 4}, 6, true, v, offset);
      check_conv(ConvSpec::conv3d(3, 1, 1), {8, 3, 4, 5, 3}, 4, true, v, offset);  // interleaved
      check_conv(ConvSpec::conv_transpose3d(4, 2, 1), {4, 32, 2, 2, 2}, 6, true, v, offset);  // scatter, weight as A
      check_conv(ConvSpec::conv2d(3, 1, 1), {2, 5, 6, 8}, 7, true, v, offset);  // vec4 stores only on whole texels
      check_conv(ConvSpec::conv2d(3, 1, 1), {1, 3, 12, 12}, 64, true, v, offset);  // a scatter's gy laid out when not on a texel
      check_conv(ConvSpec::conv2d(1), {3, 6, 4, 6}, 5, true, v, offset);  // pointwise: x and gy copied when not on a texel
      check_conv(ConvSpec::conv_transpose3d(1), {2, 8, 4, 4, 4}, 1, true, v, offset);
    }
}

TEST_CASE("Convolutions refuse bad shapes before recording", "[kernels][conv]") {
  Context& ctx = test::context();
  CHECK_THROWS_WITH(Conv(ctx, ConvSpec::conv2d(5), {1, 1, 3, 3}, 1), Catch::Contains("conv2d: kernel larger than the padded input"));
  CHECK_THROWS_WITH(Conv(ctx, ConvSpec::conv2d(3), {1, 0, 3, 3}, 1), Catch::Contains("conv2d: zero-sized input 1x0x3x3"));
  CHECK_THROWS_WITH(Conv(ctx, ConvSpec::conv3d(3), {1, 2, 3, 3}, 1), Catch::Contains("conv3d: input must have 5 dimensions"));
  CHECK_THROWS_WITH(Conv(ctx, ConvSpec::conv_transpose3d(4, 2, 1, 2), {1, 2, 3, 3, 3}, 1),
                    Catch::Contains("output_padding must be smaller than stride or dilation"));
  Conv conv(ctx, ConvSpec::conv2d(3, 1, 1), {2, 3, 8, 8}, 4);
  Tensor x = Tensor::empty(ctx, {2, 3, 8, 8}), w = Tensor::empty(ctx, {4, 3, 3, 3}), y = Tensor::empty(ctx, {2, 4, 8, 8});
  Tensor wrong = Tensor::empty(ctx, {4, 3, 5, 5});
  Recorder rec(ctx);
  CHECK_THROWS_WITH(conv.forward(rec, x, wrong, Tensor(), y),
                    Catch::Contains("conv forward: weight is 4x3x5x5, expected 4x3x3x3 (conv2d k3 s1 p1 d1 on 2x3x8x8 -> 2x4x8x8)"));
  CHECK_THROWS_WITH(conv.backward_data(rec, x, w, x), Catch::Contains("conv backward_data: output gradient is 2x3x8x8, expected 2x4x8x8"));
  CHECK(rec.dispatches() == 0);
}

// The model adds each weight gradient to what its buffer holds (accumulate): the texel GEMM's
// weight pass then reads C (gemm_maps.glsl's READS_C), and so does conv_small.comp's, the
// pass on small grids (batch 1, batches, lanes and rows past the channels, a convolution and
// transposed ones).
TEST_CASE("Weight passes add to the gradient that is there", "[kernels][conv]") {
  Context& ctx = test::context();
  const Case cases[] = {
      {ConvSpec::conv_transpose3d(4, 2, 1), {1, 16, 2, 2, 2}, 8, true},  // conv_small.comp, one sample
      {ConvSpec::conv_transpose3d(4, 2, 1), {3, 70, 2, 2, 2}, 5, false},  // conv_small.comp, batch 3
      {ConvSpec::conv3d(4, 2, 1), {2, 3, 4, 4, 4}, 16, true},             // conv_small.comp
      {ConvSpec::conv_transpose3d(4, 2, 1), {1, 5, 3, 3, 3}, 6, true},    // the GEMM core
      {ConvSpec::conv2d(3, 1, 1), {2, 3, 9, 7}, 5, true},                 // the GEMM core
  };
  for (const Case& c : cases) {
    Conv conv(ctx, c.spec, c.input, c.cout, GemmVariant::Texel);
    const Shape &ys = conv.output_shape(), &ws = conv.weight_shape();
    auto x = test::random_values(size_t(shape_numel(c.input)), 31), gy = test::random_values(size_t(shape_numel(ys)), 32);
    auto w0 = test::random_values(size_t(shape_numel(ws)), 33), b0 = test::random_values(size_t(ys[1]), 34);
    Tensor X = Tensor::from(ctx, c.input, x), GY = Tensor::from(ctx, ys, gy);
    Tensor GW = Tensor::from(ctx, ws, w0), GB = Tensor::from(ctx, {ys[1]}, b0);
    Recorder rec(ctx);
    conv.backward_weight(rec, X, GY, GW, c.bias ? GB : Tensor(), /*accumulate=*/true);
    rec.run();
    std::vector<float> gw(w0.size()), gb(b0.size());
    ref::conv_backward_weight(conv, x, gy, gw, gb);
    for (size_t i = 0; i < gw.size(); ++i) gw[i] += w0[i];
    for (size_t i = 0; i < gb.size(); ++i) gb[i] += b0[i];
    INFO(c.spec.describe() << " on " << shape_string(c.input) << " -> " << c.cout);
    CHECK(test::max_scaled_error(GW.download(), gw) < 5e-5);
    if (c.bias) CHECK(test::max_scaled_error(GB.download(), gb) < 5e-5);
  }
}

// A forward whose rows of outputs are not whole texels (8 x 10 outputs, or the 9^3 of the
// paper's conv3d, here 5^3) takes a column per output point (conv.cpp's plan_point_columns()):
// from a channels-last copy of x, or, with a kernel 4 wide, from the shifted layout the weight
// pass reads too. The weight pass that follows with `unchanged` must read the x of this step,
// not the layout it made of the last step's x in the same tensor.
TEST_CASE("A weight pass after a forward by output points reads this step's input", "[kernels][conv]") {
  Context& ctx = test::context();
  const Case cases[] = {
      {ConvSpec::conv2d(3, 1, 0), {1, 4, 10, 12}, 6, true},  // channels-last
      {ConvSpec::conv3d(4, 1, 2), {1, 3, 4, 4, 4}, 5, true},  // four x taps a step
  };
  for (const Case& c : cases) {
    Conv conv(ctx, c.spec, c.input, c.cout, GemmVariant::Texel);
    const Shape &ys = conv.output_shape(), &ws = conv.weight_shape();
    auto w = test::random_values(size_t(shape_numel(ws)), 41), b = test::random_values(size_t(ys[1]), 42);
    auto gy = test::random_values(size_t(shape_numel(ys)), 43);
    Tensor X = Tensor::empty(ctx, c.input), W = Tensor::from(ctx, ws, w), B = Tensor::from(ctx, {ys[1]}, b);
    Tensor GY = Tensor::from(ctx, ys, gy), Y = Tensor::empty(ctx, ys), GW = Tensor::empty(ctx, ws), GB = Tensor::empty(ctx, {ys[1]});
    for (uint64_t step : {1u, 2u}) {
      auto x = test::random_values(size_t(shape_numel(c.input)), 44 + step);
      X.upload(x);
      Recorder rec(ctx);
      conv.forward(rec, X, W, B, Y);
      conv.backward_weight(rec, X, GY, GW, GB, /*accumulate=*/false, /*unchanged=*/true);
      rec.run();
      std::vector<float> y(size_t(shape_numel(ys))), gw(w.size()), gb(b.size());
      ref::conv_forward(conv, x, w, b, y);
      ref::conv_backward_weight(conv, x, gy, gw, gb);
      INFO(c.spec.describe() << " on " << shape_string(c.input) << ", step " << step);
      CHECK(test::max_scaled_error(Y.download(), y) < 5e-5);
      CHECK(test::max_scaled_error(GW.download(), gw) < 5e-5);
    }
  }
}

// The paper decoder's first layer at batch 1: its weight gradient, 2048 x 512 x 64 floats
// (256 MiB), is over lavapipe's 128 MiB storage binding, so the weight pass (conv_small.comp's
// WEIGHT) runs on slices of its rows; its forward is conv_small.comp's DATA, its backward-data
// takes lanes along K (N = 8 columns).
TEST_CASE("A weight gradient larger than a storage binding is computed in slices", "[kernels][conv]") {
  const ConvSpec spec = ConvSpec::conv_transpose3d(4, 2, 1);
  Conv conv(test::context(), spec, {1, 2048, 2, 2, 2}, 512);
  REQUIRE(uint64_t(shape_numel(conv.weight_shape())) * 4 > test::context().profile().max_storage_buffer_range);
  // Texel only: the tiled variant binds the weight itself, 256 MiB, as storage (GPUs, which
  // take that variant, allow such bindings; lavapipe refuses them).
  check_conv(spec, {1, 2048, 2, 2, 2}, 512, true, GemmVariant::Texel);
}

// On a device with shaderInt64 the kernels take their STORE64 builds (shaders/store64.glsl):
// their vec4 stores go out as 64-bit words. The plain builds, which a device without it runs,
// must store the same bits: two weight passes (the texel GEMM's dense vec4 stores, with its
// products along x skipped, from 3^3; conv_small.comp's pairs, from 2^3) and the fused
// loss's dV, on both.
TEST_CASE("Kernels' builds without 64-bit stores give the same bits as with them", "[kernels][conv]") {
  Context& wide = test::context();
  ContextOptions o;
  o.int64 = false;
  Context plain(o);
  REQUIRE(!plain.profile().int64);
  if (!wide.profile().int64) {
    WARN("this device has no shaderInt64: both contexts run the plain builds");
  }
  const Shape inputs[] = {{1, 8, 3, 3, 3}, {1, 8, 2, 2, 2}};
  std::vector<float> xs[2];
  for (int i = 0; i < 2; ++i) xs[i] = test::random_values(size_t(shape_numel(inputs[i])), 21 + 10 * i);
  const int64_t B = 2, K = 3, N = 64;
  auto V = test::random_values(size_t(B * K * N), 22, 0.05f, 0.95f), P = test::random_values(size_t(B * K), 23, 0.1f, 0.6f);
  auto T = test::random_values(size_t(B * N), 24, 0, 1);
  auto run = [&](Context& ctx) {
    Recorder rec(ctx);
    std::vector<Conv> convs;  // alive until the recording has run
    convs.reserve(2);
    std::vector<Tensor> keep, gws;
    for (int i = 0; i < 2; ++i) {
      Conv& conv = convs.emplace_back(ctx, ConvSpec::conv_transpose3d(4, 2, 1), inputs[i], 6, GemmVariant::Texel);
      auto gy = test::random_values(size_t(shape_numel(conv.output_shape())), 25 + i);
      Tensor X = Tensor::from(ctx, inputs[i], xs[i]), GY = Tensor::from(ctx, conv.output_shape(), gy);
      Tensor GW = Tensor::empty(ctx, conv.weight_shape()), GB = Tensor::empty(ctx, {6});
      conv.backward_weight(rec, X, GY, GW, GB);
      keep.insert(keep.end(), {X, GY, GB}), gws.push_back(GW);
    }
    kernels::WeightedBce loss(ctx, B, K, N);
    Tensor v = Tensor::from(ctx, {B, K, N}, V), p = Tensor::from(ctx, {B, K}, P), t = Tensor::from(ctx, {B, N}, T);
    Tensor L = Tensor::empty(ctx, {1}), dV = Tensor::empty(ctx, {B, K, N}), dp = Tensor::empty(ctx, {B, K});
    loss.forward_backward(rec, v, p, t, L, dV, dp);
    rec.run();
    return std::array<std::vector<float>, 4>{gws[0].download(), gws[1].download(), dV.download(), L.download()};
  };
  const auto a = run(wide), b = run(plain);
  for (size_t i = 0; i < a.size(); ++i) CHECK(a[i] == b[i]);
}
