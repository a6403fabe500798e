// Training-kernel benchmarks: each op on the small preset's shapes and the paper preset's
// convolution shapes at batch 1, every pass timed separately, against the CPU reference
// (Eigen / plain loops) in the same run.
#include <random>

#include "bench.hpp"
#include "engine/recorder.hpp"
#include "kernels/conv.hpp"
#include "kernels/reference.hpp"

namespace nvs::bench {

namespace {

std::vector<float> random_vector(int64_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-1, 1);
  std::vector<float> v(static_cast<size_t>(n));
  for (auto& x : v) x = d(rng);
  return v;
}

ref::ConvGeom ref_geom(const kernels::Conv& c) {
  const Shape &in = c.input_shape(), &out = c.output_shape();
  const kernels::ConvSpec& s = c.spec();
  const Shape& image = s.transposed ? out : in;
  const Shape& cols = s.transposed ? in : out;
  ref::ConvGeom g{in[0], image[1], cols[1], {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}};
  for (int a = 3 - s.dims; a < 3; ++a) {
    const size_t i = size_t(2 + a - (3 - s.dims));
    g.image[a] = image[i], g.cols[a] = cols[i], g.k[a] = s.kernel[a], g.s[a] = s.stride[a], g.p[a] = s.padding[a];
    g.d[a] = s.dilation[a];
  }
  return g;
}

struct ConvCase {
  const char* preset;
  kernels::ConvSpec spec;
  Shape input;
  int64_t cout;
};

void conv_bench(Suite& s, const ConvCase& c) {
  Context& ctx = s.context();
  kernels::Conv conv(ctx, c.spec, c.input, c.cout);
  const std::string name = c.spec.transposed ? "conv_transpose3d" : c.spec.dims == 2 ? "conv2d" : "conv3d";
  const Shape &ys = conv.output_shape(), &ws = conv.weight_shape();
  auto x = random_vector(shape_numel(c.input), 1), w = random_vector(shape_numel(ws), 2), gy = random_vector(shape_numel(ys), 3);
  std::vector<float> b(size_t(ys[1]), 0.1f), y(size_t(shape_numel(ys))), gx(x.size()), gw(w.size()), gb(b.size());
  Tensor X = Tensor::from(ctx, c.input, x), W = Tensor::from(ctx, ws, w), B = Tensor::from(ctx, {ys[1]}, b);
  Tensor Y = Tensor::empty(ctx, ys), GY = Tensor::from(ctx, ys, gy), GX = Tensor::empty(ctx, c.input);
  Tensor GW = Tensor::empty(ctx, ws), GB = Tensor::empty(ctx, {ys[1]});
  const ref::ConvGeom g = ref_geom(conv);
  const bool t = c.spec.transposed;
  const std::string shape = std::string(c.preset) + " " + c.spec.describe() + " " + shape_string(c.input) + " -> " + shape_string(ys);
  Recorder rec(ctx);
  const int runs = s.options().runs;
  auto add = [&](const char* pass, const std::function<void()>& device, const std::function<void()>& cpu) {
    if (!s.wanted(name, pass)) return;
    const double ms = median_ms(runs, [&] {
      device();
      rec.run();
    });
    const double ref_ms = median_ms(std::min(runs, 3), cpu);
    Result r{name, pass, shape, ms, runs, conv.flops() / ms * 1e-6, std::nullopt, Reference{"eigen_im2col", ref_ms}};
    r.extra["reference_gflops"] = conv.flops() / ref_ms * 1e-6;
    s.add(std::move(r));
  };
  add("forward", [&] { conv.forward(rec, X, W, B, Y); },
      [&] { t ? ref::conv_transpose_forward(g, x, w, b, y) : ref::conv_forward(g, x, w, b, y); });
  add("backward_data", [&] { conv.backward_data(rec, GY, W, GX); },
      [&] { t ? ref::conv_transpose_backward_data(g, gy, w, gx) : ref::conv_backward_data(g, gy, w, gx); });
  add("backward_weight", [&] { conv.backward_weight(rec, X, GY, GW, GB); },
      [&] { t ? ref::conv_transpose_backward_weight(g, x, gy, gw, gb) : ref::conv_backward_weight(g, x, gy, gw, gb); });
}

}  // namespace

void kernel_benchmarks(Suite& s) {
  using kernels::ConvSpec;
  // The small preset: 12 views of 2 objects folded into the batch, 64 px trunk; 22 fused pairs.
  const ConvCase convs[] = {
      {"small", ConvSpec::conv2d(3, 1, 1), {24, 64, 32, 32}, 64},
      {"small", ConvSpec::conv2d(3, 1, 0), {24, 64, 16, 16}, 64},
      {"small", ConvSpec::conv3d(4, 1, 2), {22, 32, 16, 16, 16}, 64},
      {"small", ConvSpec::conv3d(3, 1, 1), {22, 9, 32, 32, 32}, 16},
      {"small", ConvSpec::conv_transpose3d(4, 2, 1), {24, 256, 2, 2, 2}, 64},
      {"small", ConvSpec::conv_transpose3d(4, 2, 1), {22, 128, 4, 4, 4}, 64},
      {"paper", ConvSpec::conv2d(3, 1, 1), {1, 64, 224, 224}, 64},
      {"paper", ConvSpec::conv2d(3, 1, 1), {1, 256, 56, 56}, 256},
      {"paper", ConvSpec::conv2d(3, 1, 0), {1, 512, 28, 28}, 512},
      {"paper", ConvSpec::conv3d(4, 1, 2), {1, 64, 8, 8, 8}, 128},
      {"paper", ConvSpec::conv_transpose3d(4, 2, 1), {1, 2048, 2, 2, 2}, 512},
      {"paper", ConvSpec::conv_transpose3d(4, 2, 1), {1, 128, 8, 8, 8}, 32},
  };
  for (const ConvCase& c : convs) {
    const std::string name = c.spec.transposed ? "conv_transpose3d" : c.spec.dims == 2 ? "conv2d" : "conv3d";
    if (s.wanted(name, "forward") || s.wanted(name, "backward_data") || s.wanted(name, "backward_weight")) conv_bench(s, c);
  }
}

}  // namespace nvs::bench
