// `nvs selftest [--size N]`: runs the device's kernels against the CPU references and times a
// GEMM, so a new user sees in seconds that the engine works on their device.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "commands.hpp"
#include "engine/context.hpp"
#include "engine/error.hpp"
#include "kernels/conv.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/gemm.hpp"
#include "kernels/reference.hpp"

namespace nvs::cli {

static std::vector<float> random_values(size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> d(-1, 1);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

static double max_rel_error(const std::vector<float>& got, const std::vector<float>& want) {
  double scale = 1e-6, err = 0;
  for (float w : want) scale = std::max(scale, double(std::fabs(w)));
  for (size_t i = 0; i < got.size(); ++i) err = std::max(err, std::fabs(double(got[i]) - want[i]));
  return err / scale;
}

static bool check_gemm(Context& ctx, std::mt19937& rng, bool ta, bool tb, int M, int N, int K) {
  auto a = random_values(size_t(M) * K, rng), b = random_values(size_t(K) * N, rng), c = random_values(size_t(M) * N, rng);
  Tensor A = Tensor::from(ctx, ta ? Shape{K, M} : Shape{M, K}, a);
  Tensor B = Tensor::from(ctx, tb ? Shape{N, K} : Shape{K, N}, b);
  Tensor C = Tensor::from(ctx, {M, N}, c);
  Recorder rec(ctx);
  kernels::gemm(rec, ta, tb, 0.5f, A, B, 2.0f, C);
  rec.run();
  ref::gemm(ta, tb, M, N, K, 0.5f, a, b, 2.0f, c);
  double err = max_rel_error(C.download(), c);
  bool ok = err < 1e-5;
  std::printf("  gemm %s%s %dx%dx%d: max relative error %.2e %s\n", ta ? "T" : "N", tb ? "T" : "N", M, N, K, err,
              ok ? "ok" : "FAILED");
  return ok;
}

// A 3-D convolution with bias, all three passes: the implicit-GEMM core the model runs on.
static bool check_conv(Context& ctx, std::mt19937& rng) {
  const kernels::ConvSpec spec = kernels::ConvSpec::conv3d(3, 1, 1);
  kernels::Conv conv(ctx, spec, {2, 5, 6, 7, 5}, 9);
  const Shape &xs = conv.input_shape(), &ys = conv.output_shape(), &ws = conv.weight_shape();
  auto x = random_values(size_t(shape_numel(xs)), rng), w = random_values(size_t(shape_numel(ws)), rng);
  auto b = random_values(size_t(ys[1]), rng), gy = random_values(size_t(shape_numel(ys)), rng);
  Tensor X = Tensor::from(ctx, xs, x), W = Tensor::from(ctx, ws, w), B = Tensor::from(ctx, {ys[1]}, b);
  Tensor GY = Tensor::from(ctx, ys, gy), Y = Tensor::empty(ctx, ys), GX = Tensor::empty(ctx, xs);
  Tensor GW = Tensor::empty(ctx, ws), GB = Tensor::empty(ctx, {ys[1]});
  Recorder rec(ctx);
  conv.forward(rec, X, W, B, Y);
  conv.backward_data(rec, GY, W, GX);
  conv.backward_weight(rec, X, GY, GW, GB);
  rec.run();
  std::vector<float> y(size_t(shape_numel(ys))), gx(x.size()), gw(w.size()), gb(b.size());
  ref::conv_forward(conv, x, w, b, y);
  ref::conv_backward_data(conv, gy, w, gx);
  ref::conv_backward_weight(conv, x, gy, gw, gb);
  const double err = std::max({max_rel_error(Y.download(), y), max_rel_error(GX.download(), gx),
                               max_rel_error(GW.download(), gw), max_rel_error(GB.download(), gb)});
  const bool ok = err < 1e-5;
  std::printf("  %s %s -> %s, forward and both backward passes: max relative error %.2e %s\n", spec.describe().c_str(),
              shape_string(xs).c_str(), shape_string(ys).c_str(), err, ok ? "ok" : "FAILED");
  return ok;
}

void add_selftest(CLI::App& app, Common& common) {
  auto* cmd = app.add_subcommand("selftest", "Check the device's kernels against CPU references and time a GEMM");
  auto size = std::make_shared<int>(1024);
  cmd->add_option("--size", *size, "Size of the timed square GEMM")->check(CLI::Range(1, 1 << 15));
  cmd->add_option("--device", common.device, "Device: index or part of its name (default: $NVS_DEVICE, then automatic)");
  cmd->callback([size, &common] {
    ContextOptions opts;
    opts.device = common.device;
    Context ctx(opts);
    std::printf("device: %s (%s), GEMM variant %s\n", ctx.profile().name.c_str(), device_type_name(ctx.profile().type),
                kernels::gemm_variant_name(kernels::gemm_variant_for(ctx.profile())));
    std::mt19937 rng(1);
    bool ok = true;
    for (int t = 0; t < 4; ++t) ok &= check_gemm(ctx, rng, t & 1, t & 2, 257, 131, 67);
    ok &= check_gemm(ctx, rng, false, false, 64, 64, 64);
    ok &= check_conv(ctx, rng);

    {
      auto x = random_values(100003, rng);
      Tensor X = Tensor::from(ctx, {int64_t(x.size())}, x), S = Tensor::empty(ctx, {1});
      Recorder rec(ctx);
      kernels::sum(rec, X, S);
      rec.run();
      double want = ref::sum(x), got = S.download()[0];
      bool sum_ok = std::fabs(got - want) < 1e-3;
      std::printf("  sum of %zu values: %.5f (reference %.5f) %s\n", x.size(), got, want, sum_ok ? "ok" : "FAILED");
      ok &= sum_ok;
    }

    const int n = *size;
    Tensor A = Tensor::empty(ctx, {n, n}), B = Tensor::empty(ctx, {n, n}), C = Tensor::empty(ctx, {n, n});
    Recorder rec(ctx);
    kernels::fill(rec, A, 0.5f);
    kernels::fill(rec, B, 0.25f);
    rec.run();
    double best = 1e30;
    for (int r = 0; r < 3; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      kernels::gemm(rec, false, false, 1.0f, A, B, 0.0f, C);
      rec.run();
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    float corner = C.slice(n - 1, n).download()[size_t(n - 1)];
    bool gemm_ok = std::fabs(corner - 0.125f * float(n)) <= 1e-4f * float(n);
    std::printf("  gemm %dx%dx%d: %.1f GFLOP/s (best of 3, %.2f ms) %s\n", n, n, n, 2.0 * n * n * double(n) / best * 1e-9,
                best * 1e3, gemm_ok ? "ok" : "FAILED");
    ok &= gemm_ok;
    if (!ok) throw Error("selftest failed on " + ctx.profile().name);
    std::printf("selftest passed\n");
  });
}

}  // namespace nvs::cli
