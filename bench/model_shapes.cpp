#include "model_shapes.hpp"

#include <algorithm>

#include "trainer/model/activation.hpp"
#include "trainer/model/batchnorm.hpp"
#include "trainer/model/conv.hpp"
#include "trainer/model/linear.hpp"
#include "trainer/model/nvs_model.hpp"
#include "trainer/model/pool.hpp"

namespace nvs::bench {

namespace {

template <class T, class Same>
void add_once(std::vector<T>& v, T item, Same same) {
  if (std::none_of(v.begin(), v.end(), [&](const T& o) { return same(o, item); })) v.push_back(std::move(item));
}

bool same_spec(const kernels::ConvSpec& a, const kernels::ConvSpec& b) { return a.describe() == b.describe(); }

}  // namespace

ModelShapes model_shapes(Context& ctx, const model::ModelConfig& c, int batch, bool batch_one) {
  ModelShapes m;
  const auto n = [&](Shape s) {
    if (batch_one) s[0] = 1;
    return s;
  };
  // Each module lives only while its layers are read: the benchmarks then allocate their own.
  model::NvsModel::visit_modules(ctx, c, batch, [&](model::Layer& layer) {
    if (const auto* conv = dynamic_cast<const model::Conv*>(&layer)) {
      const kernels::Conv& k = conv->kernel();
      add_once(m.convs, {k.spec(), n(k.input_shape()), k.output_shape()[1]},
               [](auto& a, auto& b) { return same_spec(a.spec, b.spec) && a.input == b.input && a.cout == b.cout; });
    } else if (const auto* lin = dynamic_cast<const model::Linear*>(&layer)) {
      add_once(m.linears, {batch_one ? 1 : lin->batch(), lin->kernel().in_features(), lin->kernel().out_features()},
               [](auto& a, auto& b) { return a.batch == b.batch && a.in == b.in && a.out == b.out; });
    } else if (const auto* pool = dynamic_cast<const model::MaxPool*>(&layer)) {
      add_once(m.pools, {n(pool->kernel().input_shape()), pool->kernel_size(), pool->stride(), pool->padding()},
               [](auto& a, auto& b) { return a.input == b.input && a.kernel == b.kernel && a.stride == b.stride && a.padding == b.padding; });
    } else if (const auto* bn = dynamic_cast<const model::BatchNorm*>(&layer)) {
      add_once(m.batchnorms, {n(bn->kernel().shape()), bn->act()}, [](auto& a, auto& b) { return a.shape == b.shape && a.act == b.act; });
      if (bn->act() != kernels::Act::Identity)
        add_once(m.activations, {bn->act(), n(bn->kernel().shape())}, [](auto& a, auto& b) { return a.act == b.act && a.shape == b.shape; });
    } else if (const auto* act = dynamic_cast<const model::Activation*>(&layer)) {
      add_once(m.activations, {act->act(), n(act->output_shape())}, [](auto& a, auto& b) { return a.act == b.act && a.shape == b.shape; });
    }
    std::vector<model::Parameter*> params, buffers;
    layer.collect("", params, buffers);
    for (const model::Parameter* p : params) m.parameters.push_back(shape_numel(p->value.shape()));
  });
  return m;
}

}  // namespace nvs::bench
