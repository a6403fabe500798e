#include "init.hpp"

#include "engine/error.hpp"
#include "kernels/elementwise.hpp"
#include "kernels/random.hpp"

namespace nvs::model {

namespace {

uint32_t fnv1a(const std::string& s) {
  uint32_t h = 2166136261u;
  for (unsigned char c : s) h = (h ^ c) * 16777619u;
  return h;
}

}  // namespace

void initialize(Recorder& rec, const std::vector<Parameter*>& tensors, uint64_t seed) {
  for (const Parameter* p : tensors) {
    if (p->name.empty())
      throw Error("initialize: a parameter of shape " + shape_string(p->value.shape()) + " has no name (collect it first)");
    const Init& in = p->init;
    switch (in.kind) {
      case Init::Zeros: kernels::fill(rec, p->value, 0.0f); break;
      case Init::Ones: kernels::fill(rec, p->value, 1.0f); break;
      case Init::KaimingNormal: kernels::kaiming_normal(rec, p->value, in.fan_in, seed, fnv1a(p->name)); break;
      case Init::Normal: kernels::random_normal(rec, p->value, seed, fnv1a(p->name), 0.0f, in.stddev); break;
    }
  }
}

void zero_grads(Recorder& rec, const std::vector<Parameter*>& params) {
  for (const Parameter* p : params)
    if (p->grad.defined()) kernels::fill(rec, p->grad, 0.0f);
}

}  // namespace nvs::model
