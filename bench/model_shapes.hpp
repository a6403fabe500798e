#pragma once
// The distinct kernel shapes a preset's model runs, read off the layers its builder makes
// (NvsModel::visit_modules), so that the kernel benchmarks time what training runs and follow
// the presets when they change.
#include <vector>

#include "engine/context.hpp"
#include "kernels/activation.hpp"
#include "kernels/conv.hpp"
#include "trainer/model/config.hpp"

namespace nvs::bench {

struct ModelShapes {
  struct Conv {
    kernels::ConvSpec spec;
    Shape input;
    int64_t cout;
  };
  struct Linear {
    int64_t batch, in, out;
  };
  struct Pool {
    Shape input;
    int kernel, stride, padding;
  };
  struct Activation {  // a standalone one, or the one a batch norm fuses
    kernels::Act act;
    Shape shape;
  };
  struct BatchNorm {
    Shape shape;
    kernels::Act act;
  };
  std::vector<Conv> convs;
  std::vector<Linear> linears;
  std::vector<Pool> pools;
  std::vector<Activation> activations;
  std::vector<BatchNorm> batchnorms;
  std::vector<int64_t> parameters;  // each parameter's size (not the buffers), as the optimizer sees them
};

// The model of config c at `batch` samples, each kind of layer's shapes once, in build order.
// batch_one: every shape with N = 1 (a convolution's own batch, whatever the model folds in).
ModelShapes model_shapes(Context& ctx, const model::ModelConfig& c, int batch, bool batch_one);

}  // namespace nvs::bench
