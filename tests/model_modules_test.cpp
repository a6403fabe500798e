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
  PairFusion fusion(context(), 1, 3, volume);
  Tensor x = r.device("x"), coarse = r.device("coarse"), g_fused = r.device("grad_fused");
  Recorder rec(context());
  zero_grads(rec, c.params);
  const Tensor& scores = scores_net.forward(rec, x);
  const Tensor& fused = fusion.forward(rec, scores, coarse, {0});
  fusion.backward(rec, g_fused);
  const Tensor& gx = scores_net.backward(rec, fusion.grad_scores());
  rec.run();
  const double d_scores = check_tensor(r, "scores", scores, "scores"), d_fused = check_tensor(r, "fused", fused, "fused");
  const double d_gx = check_tensor(r, "grad_x", gx, "grad_x"), d_gc = check_tensor(r, "grad_coarse", fusion.grad_coarse(), "grad_coarse");
  const double d_params = check_params(r, c);
  std::printf("pix2vox_merger: max |engine - torch| scores %.1e, fused %.1e, grad_x %.1e, grad_coarse %.1e, param grads %.1e\n", d_scores,
              d_fused, d_gx, d_gc, d_params);
  CHECK_THROWS_WITH(fusion.forward(rec, scores, coarse, {3}), Catch::Contains("base view 3 of 3"));
}
