// The whole 3D-NVS training step against the same model in PyTorch at a tiny config
// (tests/reference/modules/nvs_model_tiny.safetensors, make_model_reference.py's
// nvs_model_tiny): the config read from the file's metadata, the state_dict loaded by name, one
// record_step on the file's images, voxels and base views; then p, every pair's reconstruction,
// the loss, every parameter's gradient and every buffer after the step are compared with
// PyTorch's (the tolerances below), and the batch norms' num_batches_tracked.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "model_reference.hpp"
#include "trainer/model/nvs_model.hpp"

using namespace nvs;
using namespace nvs::model;
using namespace nvs::test;

namespace {

// p, the reconstructions, the loss and the buffers: the layers' own tolerances (kAtol, kRtol,
// element by element; measured worst 8e-7). The gradients of a loss that is a mean over 2 x 32^3
// voxels are small (largest 5e-2, some tensors' largest 5e-6), so each tensor is compared at its
// own scale: every element within kGradRtol of the tensor's largest |torch| (measured worst
// 5e-4, in NVS-Net through p). A conv bias right before a training-mode batch norm (which
// removes the mean) has a zero gradient that rounding leaves at up to ~1e-7 of the largest
// gradient of all, in PyTorch as here; a tensor whose largest |torch| is under kZeroGrad of it
// must stay under kZeroGrad on the engine too (measured 5e-7 of the largest).
constexpr double kGradRtol = 2e-3, kZeroGrad = 1e-5;

std::vector<int> parse_base(const std::string& s) {
  std::vector<int> base;
  std::stringstream in(s);
  for (std::string v; std::getline(in, v, ',');) base.push_back(std::stoi(v));
  return base;
}

}  // namespace

TEST_CASE("The whole model's training step matches PyTorch's: p, reconstructions, loss, every gradient and buffer",
          "[model][pytorch][conv]") {
  Reference r("nvs_model_tiny");
  const ModelConfig config = from_json(nlohmann::json::parse(r.meta("config")), r.name + " config");
  const std::vector<int> base = parse_base(r.meta("base"));
  NvsModel model(context(), config, int(base.size()));
  Collected c{model.parameters(), model.buffers(), model.counters()};
  load_state(r, c);
  int64_t count = 0;
  for (Parameter* p : c.params) count += shape_numel(p->value.shape());
  CHECK(count == std::stoll(r.meta("parameters")));

  Tensor images = r.device("images"), voxels = r.device("voxels");
  Recorder rec(context());
  model.record_step(rec, images, voxels, base);
  rec.run();

  auto expect = [&](const std::string& what, const Tensor& got, const std::string& key) {
    REQUIRE(got.shape() == r.shape(key));
    const Closeness k = compare(got.download(), r.values(key), kAtol, kRtol);
    INFO(r.name << ": " << what << " max |engine - torch| " << k.max_diff);
    CHECK(k.ok);
    return k.max_diff;
  };
  const double d_p = expect("p", model.probabilities(), "p");
  const double d_v = expect("reconstructions", model.reconstructions(), "reconstructions");
  const double d_loss = expect("loss", model.loss(), "loss");
  double largest = 0;  // over every parameter gradient PyTorch computed
  for (Parameter* p : c.params)
    for (float w : r.values("grad." + p->name)) largest = std::max(largest, double(std::fabs(w)));
  double d_grad = 0, d_zero = 0, d_buffers = 0;
  std::string worst;
  int zero_tensors = 0;
  for (Parameter* p : c.params) {
    const std::vector<float>& want = r.values("grad." + p->name);
    const std::vector<float> got = p->grad.download();
    REQUIRE(got.size() == want.size());
    double scale = 0, diff = 0, got_max = 0;
    for (size_t i = 0; i < want.size(); ++i) {
      scale = std::max(scale, double(std::fabs(want[i])));
      diff = std::max(diff, std::fabs(double(got[i]) - double(want[i])));
      got_max = std::max(got_max, double(std::fabs(got[i])));
    }
    INFO(r.name << ": grad." << p->name << " largest |torch| " << scale << ", |engine| " << got_max << ", max |engine - torch| " << diff
                << " (largest gradient " << largest << ")");
    if (scale < kZeroGrad * largest) {
      CHECK(got_max < kZeroGrad * largest);
      d_zero = std::max(d_zero, got_max / largest), ++zero_tensors;
    } else {
      CHECK(diff <= kGradRtol * scale);
      if (diff / scale > d_grad) d_grad = diff / scale, worst = p->name;
    }
  }
  for (Parameter* b : c.buffers) d_buffers = std::max(d_buffers, expect(b->name, b->value, "state_out." + b->name));
  for (Counter* k : c.counters) {
    INFO(r.name << ": " << k->name);
    CHECK(double(k->value) == r.values("state_out." + k->name).at(0));
  }
  // NvsModel::visit_modules builds the modules as the model does (nvs-bench reads their layers'
  // shapes through it): the layers it visits hold the model's parameters.
  std::vector<Shape> model_shapes, visited;
  for (Parameter* p : c.params) model_shapes.push_back(p->value.shape());
  NvsModel::visit_modules(context(), config, int(base.size()), [&](Layer& l) {
    std::vector<Parameter*> params, buffers;
    l.collect("", params, buffers);
    for (Parameter* p : params) visited.push_back(p->value.shape());
  });
  std::sort(model_shapes.begin(), model_shapes.end());
  std::sort(visited.begin(), visited.end());
  CHECK(visited == model_shapes);
  std::printf("nvs_model_tiny (%lld parameters in %zu tensors, loss %.6f): max |engine - torch| p %.1e, reconstructions %.1e, loss %.1e, "
              "buffers %.1e; param grads %.1e of their tensor's largest (worst %s), %d zero-but-rounding tensors at most %.1e of the "
              "largest gradient\n",
              static_cast<long long>(count), c.params.size(), double(model.loss().download()[0]), d_p, d_v, d_loss, d_buffers, d_grad,
              worst.c_str(), zero_tensors, d_zero);
}
