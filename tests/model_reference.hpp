#pragma once
// Checking a model layer against the torch.nn module of the same structure
// (tests/reference/modules/*.safetensors, made by make_model_reference.py): its parameters are
// loaded from the module's state_dict by the names collect() gives them, which must be exactly
// PyTorch's keys; forward, dL/dx, dL/dparam and the updated buffers are then compared element
// by element, |engine - torch| <= atol + rtol |torch|.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "engine/recorder.hpp"
#include "reference_case.hpp"
#include "support.hpp"
#include "trainer/model/init.hpp"
#include "trainer/model/layer.hpp"

namespace nvs::test {

using model::Counter;
using model::Layer;
using model::Parameter;

inline constexpr double kAtol = 1e-5, kRtol = 1e-4;

// A case of tests/reference/modules/.
struct Reference : ReferenceCase {
  explicit Reference(const std::string& n) : ReferenceCase("modules/" + n) {}
  bool training() const { return meta("training") == "1"; }
};

struct Collected {
  std::vector<Parameter*> params, buffers;
  std::vector<Counter*> counters;
};

inline Collected collect(Layer& layer, const std::string& prefix = "") {
  Collected c;
  layer.collect(prefix, c.params, c.buffers);
  layer.collect_counters(prefix, c.counters);
  return c;
}

// Uploads state.<key> into every parameter and buffer and sets every counter, by name; the
// collected names and the state_dict's keys must be the same set.
inline void load_state(const Reference& r, Collected& c) {
  std::set<std::string> torch_keys, ours;
  for (const auto& [key, t] : r.file.tensors)
    if (key.rfind("state.", 0) == 0) torch_keys.insert(key.substr(6));
  for (Parameter* p : c.params) ours.insert(p->name);
  for (Parameter* p : c.buffers) ours.insert(p->name);
  for (Counter* k : c.counters) ours.insert(k->name);
  INFO(r.name << ": state_dict keys");
  CHECK(ours == torch_keys);
  for (auto* list : {&c.params, &c.buffers})
    for (Parameter* p : *list) {
      INFO(r.name << ": " << p->name);
      REQUIRE(r.shape("state." + p->name) == p->value.shape());
      p->value.upload(r.values("state." + p->name));
    }
  for (Counter* k : c.counters) k->value = int64_t(r.values("state." + k->name).at(0));
}

// The largest |got - want| and whether every element is within atol + rtol |want| -- or, for
// a parameter gradient (Scale::Tensor), within atol + rtol max|want|: each element is a sum over
// the batch and every position (10^4 - 10^5 terms for a 3-D layer), whose small elements are
// differences of large terms that float32 sums in another order cannot match element by element.
// The scale is at least 1: a conv bias before a batch norm has a gradient that is zero but for
// rounding (the norm removes the mean), sums of terms of order 1 that cancel.
struct Closeness {
  double max_diff = 0;
  bool ok = true;
};
enum class Scale { Element, Tensor };
inline Closeness compare(const std::vector<float>& got, const std::vector<float>& want, double atol, double rtol, float want_scale = 1,
                         Scale scale = Scale::Element) {
  REQUIRE(got.size() == want.size());
  double largest = 0;
  for (float w : want) largest = std::max(largest, std::fabs(double(w) * want_scale));
  Closeness c;
  for (size_t i = 0; i < got.size(); ++i) {
    const double w = double(want[i]) * want_scale, d = std::fabs(double(got[i]) - w);
    c.max_diff = std::max(c.max_diff, d);
    c.ok = c.ok && d <= atol + rtol * (scale == Scale::Tensor ? std::max(largest, 1.0) : std::fabs(w));
  }
  return c;
}

// Runs the layer `uses` times (forward then backward, in one recording, gradients zeroed once
// before) on the reference's x and grad_out, and checks out, grad_x, grad.<key> (times `uses`),
// state_out.<key> and the counters; prints the worst differences.
inline void check_module(const Reference& r, Layer& layer, int uses = 1, double atol = kAtol, double rtol = kRtol) {
  Context& ctx = context();
  Collected c = collect(layer);
  load_state(r, c);
  layer.set_training(r.training());
  REQUIRE(layer.output_shape() == r.shape("out"));
  Tensor x = r.device("x"), gy = r.device("grad_out");
  Recorder rec(ctx);
  zero_grads(rec, c.params);
  const Tensor* out = nullptr;
  const Tensor* gx = nullptr;
  for (int u = 0; u < uses; ++u) {
    out = &layer.forward(rec, x);
    gx = &layer.backward(rec, gy);
  }
  rec.run();
  auto expect = [&](const std::string& what, const std::vector<float>& got, const std::string& key, float times = 1,
                    Scale scale = Scale::Element) {
    const Closeness k = compare(got, r.values(key), atol, rtol, times, scale);
    INFO(r.name << ": " << what << " max |engine - torch| " << k.max_diff);
    CHECK(k.ok);
    return k.max_diff;
  };
  const double out_diff = expect("out", out->download(), "out");
  const double gx_diff = expect("grad_x", gx->download(), "grad_x");
  double param_diff = 0, buffer_diff = 0;
  for (Parameter* p : c.params)
    param_diff = std::max(param_diff, expect("grad." + p->name, p->grad.download(), "grad." + p->name, float(uses), Scale::Tensor));
  // Buffers move once per training forward: compared after one use only.
  if (uses == 1)
    for (Parameter* b : c.buffers) buffer_diff = std::max(buffer_diff, expect(b->name, b->value.download(), "state_out." + b->name));
  for (Counter* k : c.counters) {
    INFO(r.name << ": " << k->name);
    CHECK(double(k->value) == r.values("state_out." + k->name).at(0) + (uses - 1) * (r.training() ? 1 : 0));
  }
  std::printf("%-26s x%d: max |engine - torch| out %.1e, grad_x %.1e, param grads %.1e, buffers %.1e (%zu parameters)\n",
              r.name.c_str(), uses, out_diff, gx_diff, param_diff, buffer_diff, c.params.size());
}


}  // namespace nvs::test
