// The training step of a preset (the small one by default), as `nvs train` will run it: one
// recording of the forward and backward of every module and Adam, submitted and waited for.
// Random images and targets; samples/s and the device memory the step holds at its peak. The
// reference is the same step in PyTorch on the CPU (bench/torch_train_step.py, run with Debian's
// /usr/bin/python3 in the same run, as many timed steps); without Python or PyTorch the result
// says why there is none.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "bench.hpp"
#include "kernels/optimizer.hpp"
#include "kernels/random.hpp"
#include "trainer/model/config.hpp"
#include "trainer/model/init.hpp"
#include "trainer/model/nvs_model.hpp"

namespace nvs::bench {

namespace {

// bench/torch_train_step.py's JSON for `runs` timed steps of config c at `batch`, or
// {"error": why there is none}. The script gets c as a file, so both sides build one model.
nlohmann::json torch_step(const model::ModelConfig& c, int batch, int runs) {
  namespace fs = std::filesystem;
  const char* python = "/usr/bin/python3";
  const fs::path script = fs::path(NVS_SOURCE_DIR) / "bench" / "torch_train_step.py";
  if (access(python, X_OK) != 0) return {{"error", std::string(python) + " is missing"}};
  if (!fs::exists(script)) return {{"error", script.string() + " is missing"}};
  const fs::path config = fs::temp_directory_path() / ("nvs-bench-config-" + std::to_string(getpid()) + ".json");
  std::ofstream(config) << model::to_json(c).dump();
  const std::string command = std::string(python) + " '" + script.string() + "' --config '" + config.string() + "' --runs " +
                              std::to_string(runs) + " --batch " + std::to_string(batch);
  std::string out;
  int status = -1;
  if (FILE* f = popen(command.c_str(), "r")) {
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
    status = pclose(f);
  }
  std::error_code ec;
  fs::remove(config, ec);
  const nlohmann::json j = nlohmann::json::parse(out, nullptr, /*allow_exceptions=*/false);
  if (j.is_object() && j.contains("error")) return j;
  if (status != 0 || !j.is_object() || !j.contains("median_ms")) {
    const std::string how = status == -1 ? "did not start" : WIFEXITED(status) ? "exited with " + std::to_string(WEXITSTATUS(status)) : "was killed";
    return {{"error", script.filename().string() + " " + how + (out.empty() ? "" : ": " + out.substr(0, 200))}};
  }
  return j;
}

}  // namespace

void train_benchmarks(Suite& s) {
  if (!s.wanted("train_step", "step")) return;
  using namespace nvs::model;
  Context& ctx = s.context();
  const ModelConfig c = preset("small");
  const int batch = c.training.batch;  // the preset's: per sample 11 views through the trunk and decoder, 11 pairs refined
  const uint64_t before = ctx.allocator().stats().in_use;
  NvsModel model(ctx, c, batch);
  std::vector<std::pair<Tensor, Tensor>> pg;
  for (Parameter* q : model.parameters()) pg.emplace_back(q->value, q->grad);
  kernels::Optimizer adam(ctx, c.training.optimizer.kernel(), pg);
  Tensor images = Tensor::empty(ctx, {batch, c.views, 3, c.image_size, c.image_size});
  Tensor voxels = Tensor::empty(ctx, {batch, int64_t(c.voxel_dim) * c.voxel_dim * c.voxel_dim});
  {
    Recorder rec(ctx);
    initialize(rec, model.parameters(), 0);
    initialize(rec, model.buffers(), 0);
    kernels::random_uniform(rec, images, 1, 0, -1.0f, 1.0f);
    kernels::random_uniform(rec, voxels, 2, 0, 0.0f, 1.0f);
    rec.run();
  }
  int64_t step = 0;
  Recorder rec(ctx);
  const std::vector<int> base(size_t(batch), 3);
  const double ms = median_ms(s.options().runs, [&] {
    model.record_step(rec, images, voxels, base);
    adam.step(rec, ++step);
    rec.run();
  });
  char shape[128];
  std::snprintf(shape, sizeof shape, "small preset, batch %d x %d views, %d px, %d^3", batch, c.views, c.image_size, c.voxel_dim);
  Result r{"train_step", "step", shape, ms, s.options().runs};
  r.extra["samples_per_s"] = double(batch) / ms * 1e3;
  const double gflop = estimate_flops(c).forward() * 1e-9;
  r.extra["gflop_per_sample"] = 3 * gflop;  // forward + two backward products
  // Nothing is allocated inside a step, so what the model, Adam and the batch hold is its peak.
  r.extra["peak_device_mib"] = double(ctx.allocator().stats().in_use - before) / (1 << 20);
  int64_t parameters = 0;
  for (const Parameter* q : model.parameters()) parameters += shape_numel(q->value.shape());
  r.extra["parameters"] = parameters;
  // The reference counts only if it is this model: the same parameters and forward FLOPs.
  const nlohmann::json torch = torch_step(c, batch, s.options().runs);
  if (torch.contains("error"))
    r.extra["reference_missing"] = torch["error"];
  else if (torch.value("parameters", int64_t(-1)) != parameters || std::fabs(torch.value("gflop_forward_per_sample", 0.0) - gflop) > 1e-6 * gflop)
    r.extra["reference_missing"] = "the PyTorch model has " + torch.value("parameters", nlohmann::json()).dump() + " parameters and " +
                                   torch.value("gflop_forward_per_sample", nlohmann::json()).dump() + " GFLOP forward per sample, this one " +
                                   std::to_string(parameters) + " and " + std::to_string(gflop);
  else {
    r.reference = Reference{"pytorch " + torch.value("torch", std::string("?")) + " cpu " + std::to_string(torch.value("threads", 0)) + " threads",
                            torch["median_ms"].get<double>()};
    r.extra["reference_samples_per_s"] = torch["samples_per_s"];
  }
  s.add(std::move(r));
}

}  // namespace nvs::bench
