// The reconstruction modules against Pix2Vox's own (models/decoder.py, merger.py, refiner.py)
// at tiny widths: tests/reference/modules/pix2vox_*.safetensors, made by
// make_model_reference.py. Names, outputs, input gradients, parameter gradients and running
// statistics are compared as for the layers (model_reference.hpp).
#include "model_reference.hpp"
#include "trainer/model/decoder.hpp"
#include "trainer/model/fusion.hpp"
#include "trainer/model/refiner.hpp"

using namespace nvs;
using namespace nvs::model;
using namespace nvs::test;

namespace {

// Every parameter gradient and buffer of `c` against the reference; returns the worst gradient difference.
double check_params(const Reference& r, const Collected& c) {
  double worst = 0;
  for (Parameter* p : c.params) {
    const Closeness k = compare(p->grad.download(), r.values("grad." + p->name), kAtol, kRtol, 1, Scale::Tensor);
    INFO(r.name << ": grad." << p->name << " max |engine - torch| " << k.max_diff);
    CHECK(k.ok);
    worst = std::max(worst, k.max_diff);
  }
  for (Parameter* b : c.buffers) {
    INFO(r.name << ": " << b->name);
    CHECK(compare(b->value.download(), r.values("state_out." + b->name), kAtol, kRtol).ok);
  }
  return worst;
}

double check_tensor(const Reference& r, const char* what, const Tensor& got, const std::string& key) {
  const Closeness k = compare(got.download(), r.values(key), kAtol, kRtol);
  INFO(r.name << ": " << what << " max |engine - torch| " << k.max_diff);
  CHECK(k.ok);
  return k.max_diff;
}

}  // namespace

TEST_CASE("Refiner matches Pix2Vox's refiner, skips and bottleneck included", "[modules][pytorch][conv]") {
  Reference r("pix2vox_refiner");
  Refiner refiner(context(), r.shape("x"), {2, 4, 8}, std::stoll(r.meta("hidden")));
  check_module(r, refiner);
}

TEST_CASE("Decoder matches Pix2Vox's decoder: raw features and coarse volume", "[modules][pytorch][conv]") {
  Reference r("pix2vox_decoder");
  Decoder decoder(context(), r.shape("x"), {8, 4, 2, 2});
  Collected c = collect(decoder);
  load_state(r, c);
  decoder.set_training(r.training());
  REQUIRE(decoder.output_shape() == r.shape("raw"));
  // PyTorch's loss reads the coarse volume twice, as raw's last channel and on its own: the
  // gradient the decoder gets for that channel is the sum of the two.
  std::vector<float> g = r.values("grad_raw");
  const std::vector<float>& gc = r.values("grad_coarse");
  const size_t offset = g.size() - gc.size();  // batch 1: the last channel is the last block
  for (size_t i = 0; i < gc.size(); ++i) g[offset + i] += gc[i];
  Tensor x = r.device("x"), gy = Tensor::from(context(), r.shape("grad_raw"), g);
  Recorder rec(context());
  zero_grads(rec, c.params);
  const Tensor& raw = decoder.forward(rec, x);
  const Tensor& gx = decoder.backward(rec, gy);
  rec.run();
  const double d_raw = check_tensor(r, "raw", raw, "raw"), d_coarse = check_tensor(r, "coarse", decoder.coarse(), "coarse");
  const double d_gx = check_tensor(r, "grad_x", gx, "grad_x"), d_params = check_params(r, c);
  std::printf("pix2vox_decoder: max |engine - torch| raw %.1e, coarse %.1e, grad_x %.1e, param grads %.1e\n", d_raw, d_coarse, d_gx, d_params);
}

TEST_CASE("Fusion matches Pix2Vox's merger: score maps per view, softmax over each pair, clamp", "[modules][pytorch][conv]") {
  Reference r("pix2vox_merger");
  REQUIRE(r.meta("pairs") == "0,0;0,1;0,2");  // one sample, base view 0, three candidates
  Sequential scores_net(context(), r.shape("x"));
  build_score_net(scores_net, {4, 2, 1});
  Collected c = collect(scores_net);
  load_state(r, c);
  scores_net.set_training(r.training());
  const Shape volume(r.shape("coarse").begin() + 1, r.shape("coarse").end());
  ViewSetFusion fusion(context(), 1, 3, 1, volume);
  Tensor x = r.device("x"), coarse = r.device("coarse"), g_fused = r.device("grad_fused");
  Recorder rec(context());
  zero_grads(rec, c.params);
  const Tensor& scores = scores_net.forward(rec, x);
  const Tensor& fused = fusion.forward(rec, scores, coarse, seen_bases({0}));
  fusion.backward(rec, g_fused);
  const Tensor& gx = scores_net.backward(rec, fusion.grad_scores());
  rec.run();
  const double d_scores = check_tensor(r, "scores", scores, "scores"), d_fused = check_tensor(r, "fused", fused, "fused");
  const double d_gx = check_tensor(r, "grad_x", gx, "grad_x"), d_gc = check_tensor(r, "grad_coarse", fusion.grad_coarse(), "grad_coarse");
  const double d_params = check_params(r, c);
  std::printf("pix2vox_merger: max |engine - torch| scores %.1e, fused %.1e, grad_x %.1e, grad_coarse %.1e, param grads %.1e\n", d_scores,
              d_fused, d_gx, d_gc, d_params);
  CHECK_THROWS_WITH(fusion.forward(rec, scores, coarse, seen_bases({3})), Catch::Contains("seen view 3 of 3"));
}

TEST_CASE("Fusion of view sets: each candidate with every view its sample has seen, softmax across the set", "[modules]") {
  // Two samples of four views, two seen views each; 2^3 volumes. Coarse values in (0, 1), so the
  // clamp passes the convex combination through and its gradient is 1.
  const int64_t B = 2, V = 4, S = 8;
  const SeenViews seen = {{0, 2}, {3, 1}};
  const std::vector<float> scores = random_values(size_t(B * V * S), 11, -2, 2), coarse = random_values(size_t(B * V * S), 12, 0.05f, 0.95f);
  const std::vector<float> g = random_values(size_t(B * V * S), 13);
  ViewSetFusion fusion(context(), B, V, 3, {1, 2, 2, 2});
  const Tensor s = Tensor::from(context(), {B * V, 1, 2, 2, 2}, scores), c = Tensor::from(context(), {B * V, 1, 2, 2, 2}, coarse);
  Recorder rec(context());
  const Tensor& fused = fusion.forward(rec, s, c, seen);
  fusion.backward(rec, Tensor::from(context(), {B * V, 1, 2, 2, 2}, g));
  rec.run();

  // The host's: set (b, i) = seen[b] + {i}; w = softmax of the members' scores voxel by voxel;
  // fused = sum_k w_k c_k; dc_k = g w_k, ds_k = g w_k (c_k - fused), added to the member's view.
  std::vector<double> want(size_t(B * V * S)), g_s(want.size()), g_c(want.size());
  for (int64_t b = 0; b < B; ++b)
    for (int64_t i = 0; i < V; ++i)
      for (int64_t x = 0; x < S; ++x) {
        std::vector<int64_t> rows;
        for (int v : seen[size_t(b)]) rows.push_back((b * V + v) * S + x);
        rows.push_back((b * V + i) * S + x);
        double top = -1e30, z = 0, mix = 0;
        for (int64_t r : rows) top = std::max(top, double(scores[size_t(r)]));
        for (int64_t r : rows) z += std::exp(scores[size_t(r)] - top);
        for (int64_t r : rows) mix += std::exp(scores[size_t(r)] - top) / z * coarse[size_t(r)];
        const size_t out = size_t((b * V + i) * S + x);
        want[out] = mix;
        for (int64_t r : rows) {
          const double w = std::exp(scores[size_t(r)] - top) / z;
          g_c[size_t(r)] += g[out] * w;
          g_s[size_t(r)] += g[out] * w * (coarse[size_t(r)] - mix);
        }
      }
  auto as_float = [](const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); };
  CHECK(max_scaled_error(fused.download(), as_float(want)) < 1e-6);
  CHECK(max_scaled_error(fusion.grad_coarse().download(), as_float(g_c)) < 1e-6);
  CHECK(max_scaled_error(fusion.grad_scores().download(), as_float(g_s)) < 1e-6);

  // One seen view is the paper's pairs; sets must be alike, distinct and within the model's views.
  Recorder bad(context());
  CHECK_THROWS_WITH(fusion.forward(bad, s, c, {{0, 1}, {2}}), Catch::Contains("the same number of views"));
  CHECK_THROWS_WITH(fusion.forward(bad, s, c, {{0, 1, 2, 3}, {0, 1, 2, 3}}), Catch::Contains("1 to 3"));
  CHECK_THROWS_WITH(fusion.forward(bad, s, c, {{1, 1}, {0, 2}}), Catch::Contains("view 1 seen twice"));
}
