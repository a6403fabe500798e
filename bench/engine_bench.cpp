// Engine benchmarks: GEMM against Eigen, dispatch latency, the FMA ceiling.
#include <random>

#include "bench.hpp"
#include "engine/recorder.hpp"
#include "kernels/dispatch.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/gemm.hpp"
#include "kernels/reference.hpp"

namespace nvs::bench {

static void gemm_bench(Suite& s, int n, kernels::GemmVariant variant) {
  Context& ctx = s.context();
  const std::string shape = std::to_string(n) + "x" + std::to_string(n) + "x" + std::to_string(n);
  std::mt19937 rng(n);
  std::uniform_real_distribution<float> d(-1, 1);
  std::vector<float> a(size_t(n) * n), b(a.size()), c(a.size());
  for (auto& x : a) x = d(rng);
  for (auto& x : b) x = d(rng);
  Tensor A = Tensor::from(ctx, {n, n}, a), B = Tensor::from(ctx, {n, n}, b), C = Tensor::empty(ctx, {n, n});
  Recorder rec(ctx);
  const double flop = 2.0 * n * n * double(n);
  // Small problems run several GEMMs per submission so submission overhead stays out of it.
  const int reps = std::max(1, int(2e9 / flop / 4));
  double ms = median_ms(s.options().runs, [&] {
                for (int r = 0; r < reps; ++r) kernels::gemm(rec, false, false, 1.0f, A, B, 0.0f, C, variant);
                rec.run();
              }) / reps;
  double ref_ms = median_ms(s.options().runs, [&] { ref::gemm(false, false, n, n, n, 1.0f, a, b, 0.0f, c); });
  Result r{"gemm", "forward", shape, ms, s.options().runs, flop / ms * 1e-6, std::nullopt, Reference{"eigen", ref_ms}};
  r.extra["variant"] = kernels::gemm_variant_name(variant);
  r.extra["reference_gflops"] = flop / ref_ms * 1e-6;
  s.add(std::move(r));
}

static void dispatch_latency(Suite& s) {
  Context& ctx = s.context();
  auto& p = kernels::pipeline(ctx, "empty", "empty", {}, {}, 0);
  Recorder rec(ctx);
  double one = median_ms(std::max(s.options().runs, 51), [&] {
    rec.dispatch(p, {}, 1);
    rec.run();
  });
  s.add({"empty_dispatch", "submit", "1 dispatch + fence", one, std::max(s.options().runs, 51)});
  // Dependent dispatches in one command buffer, each behind a barrier: the per-kernel cost
  // inside a recorded training step.
  Tensor t = Tensor::empty(ctx, {64});
  constexpr int kChain = 200;
  double chain = median_ms(s.options().runs, [&] {
    for (int i = 0; i < kChain; ++i) kernels::fill(rec, t, float(i));
    rec.run();
  });
  Result r{"empty_dispatch", "recorded", std::to_string(kChain) + " dependent fills", chain / kChain, s.options().runs};
  r.extra["barriers"] = rec.barriers();
  s.add(std::move(r));
}

static void fma_peak(Suite& s) {
  Context& ctx = s.context();
  constexpr uint32_t kLocal = 64, kIters = 4096, kChains = 8;
  const uint32_t groups = 512;
  auto& p = kernels::pipeline(ctx, "fma_peak", "fma_peak", {BindingKind::Storage}, {kLocal, kIters}, 8);
  Tensor out = Tensor::empty(ctx, {int64_t(groups) * kLocal});
  Recorder rec(ctx);
  struct {
    float a, b;
  } push{0.999f, 0.001f};
  double ms = median_ms(s.options().runs, [&] {
    rec.dispatch(p, {nvs::out(out)}, push, groups);
    rec.run();
  });
  const double flop = double(groups) * kLocal * kIters * kChains * 4 * 2;
  s.add({"fma_peak", "forward", std::to_string(groups * kLocal) + " invocations", ms, s.options().runs, flop / ms * 1e-6});
}

void engine_benchmarks(Suite& s) {
  if (s.wanted("empty_dispatch", "submit")) dispatch_latency(s);
  if (s.wanted("fma_peak", "forward")) fma_peak(s);
  const auto variant = kernels::gemm_variant_for(s.context().profile());
  if (s.wanted("gemm", "forward"))
    for (int n : {256, 512, 1000, 1024, 1088, 2048}) gemm_bench(s, n, variant);
}

}  // namespace nvs::bench
