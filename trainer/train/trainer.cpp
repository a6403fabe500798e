#include "trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "engine/error.hpp"
#include "kernels/optimizer.hpp"
#include "trainer/commands/progress.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/device_batches.hpp"
#include "trainer/data/file_io.hpp"
#include "trainer/data/seeded_random.hpp"
#include "trainer/model/checkpoint.hpp"
#include "trainer/model/config.hpp"
#include "trainer/model/init.hpp"
#include "trainer/model/nvs_model.hpp"
#include "trainer/model/pretrained.hpp"
#include "trainer/train/metrics_log.hpp"
#include "trainer/train/validation.hpp"

namespace nvs::train {

namespace fs = std::filesystem;
using model::Mode;
using model::ModelConfig;
using Clock = std::chrono::steady_clock;

namespace {

constexpr uint64_t kViewStream = 3;  // apart from the loader's shuffle (1) and augmentation (2)

// A sample's seen views for one step: its base, then count - 1 distinct others, all at random
// (for count 1 the same draws as the base alone always took).
model::SeenViews::value_type draw_seen_views(data::SeededRandom& draw, int views, int count) {
  std::vector<int> seen = {int(draw.below(uint64_t(views)))};
  while (int(seen.size()) < count) {
    const int v = int(draw.below(uint64_t(views)));
    if (std::find(seen.begin(), seen.end(), v) == seen.end()) seen.push_back(v);
  }
  return seen;
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The run's config: a new run's from the preset and the command line; a resumed run's from
// its checkpoint, which the command line may only extend (more epochs), not change.
ModelConfig resolve_config(Context& ctx, const TrainOptions& o, const model::Checkpoint* resumed) {
  if (resumed) {
    ModelConfig c = resumed->info.config;
    const std::string where = resumed->path.string();
    auto refuse = [&](const char* flag, const std::string& here, const std::string& there) {
      throw Error(where + ": " + flag + " " + here + " differs from the run's " + there + "; a resumed run keeps its settings");
    };
    if (o.batch && *o.batch != c.training.batch) refuse("--batch", std::to_string(*o.batch), std::to_string(c.training.batch));
    if (o.lr && *o.lr != c.training.optimizer.lr) refuse("--lr", std::to_string(*o.lr), std::to_string(c.training.optimizer.lr));
    if (o.seed && *o.seed != c.training.seed) refuse("--seed", std::to_string(*o.seed), std::to_string(c.training.seed));
    if (!o.preset.empty()) {
      ModelConfig asked = model::preset(o.preset);
      asked.training = c.training;
      if (!(asked == c)) refuse("--preset", o.preset, "model (RUN/config.json)");
    }
    if (o.epochs) c.training.epochs = *o.epochs;
    return model::from_json(model::to_json(c), where);
  }
  ModelConfig c = model::preset(o.preset.empty() ? model::default_preset_for(ctx.profile().type) : o.preset);
  if (o.epochs) c.training.epochs = *o.epochs;
  if (o.batch) c.training.batch = *o.batch;
  if (o.lr) c.training.optimizer.lr = *o.lr;
  if (o.seed) c.training.seed = *o.seed;
  return model::from_json(model::to_json(c), "the command line's settings");
}

std::vector<const data::ObjectEntry*> pointers(const std::vector<data::ObjectEntry>& v) {
  std::vector<const data::ObjectEntry*> out;
  for (const auto& e : v) out.push_back(&e);
  return out;
}

bool all_finite(const std::vector<float>& v) {
  return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

// The first tensor of the step that is not finite, in the order the step made them.
std::string first_non_finite(const model::NvsModel& m) {
  if (!all_finite(m.probabilities().download())) return "NVS-Net's view probabilities p";
  if (!all_finite(m.reconstructions().download())) return "the pair reconstructions";
  for (const model::Parameter* q : m.parameters())
    if (!all_finite(q->grad.download())) return "the gradient of " + q->name;
  for (const model::Parameter* q : m.parameters())
    if (!all_finite(q->value.download())) return q->name + " (after the update)";
  return "none of the model's tensors (the loss alone)";
}

}  // namespace

TrainResult train(Context& ctx, const TrainOptions& o, const std::atomic<bool>& stop) {
  const auto started = Clock::now();
  const fs::path last = o.out / "last.safetensors", best = o.out / "best.safetensors";
  std::error_code ec;
  std::optional<model::Checkpoint> resumed;
  if (o.resume && !o.init_trunk.empty())
    throw Error("--init-trunk " + o.init_trunk.string() + ": a resumed run keeps the trunk it trained (" + last.string() +
                "); --init-trunk starts a new run");
  if (o.resume && !o.warm_start.empty())
    throw Error("--warm-start " + o.warm_start.string() + ": a resumed run keeps the weights it trained (" + last.string() +
                "); --warm-start starts a new run");
  if (!o.init_trunk.empty() && !o.warm_start.empty())
    throw Error("--warm-start " + o.warm_start.string() + ": holds a trunk already; --init-trunk " + o.init_trunk.string() +
                " would be overwritten");
  if (o.resume) {
    if (!fs::exists(last, ec)) throw Error(last.string() + ": nothing to resume (no such file)");
    resumed = model::load_checkpoint(last);
  } else if (fs::exists(last, ec)) {
    throw Error(o.out.string() + ": already holds a run (last.safetensors); pass --resume to continue it, or another --out");
  }
  const ModelConfig config = resolve_config(ctx, o, resumed ? &*resumed : nullptr);
  const model::TrainingConfig& tc = config.training;
  const bool nvs = config.mode == Mode::Nvs;

  const data::Dataset dataset = data::Dataset::open(o.data);
  if (dataset.view_count() < config.views)
    throw Error(o.data.string() + ": objects have " + std::to_string(dataset.view_count()) + " views; the model needs " +
                std::to_string(config.views) + " (the first entries of the view table)");
  const std::vector<data::ObjectEntry> train_objects = dataset.split_with_views(data::Split::Train, config.views);
  const std::vector<data::ObjectEntry> val_objects = dataset.split_with_views(data::Split::Val, config.views);
  if (int64_t(train_objects.size()) < tc.batch)
    throw Error(o.data.string() + ": " + std::to_string(train_objects.size()) + " training objects, fewer than one batch of " +
                std::to_string(tc.batch));

  fs::create_directories(o.out, ec);
  if (ec) throw Error(o.out.string() + ": cannot create the run directory: " + ec.message());
  const data::DirectoryLock lock(o.out, "nvs train");
  data::remove_stale_temporaries(o.out);  // a killed run's half-written checkpoint or config
  data::write_file_atomically(o.out / "config.json", model::to_json(config).dump(2) + "\n");

  int64_t step = 0, epoch = 0, batch_in_epoch = 0;
  double best_iou = -1, epoch_loss_sum = 0;
  int64_t best_epoch = -1, epoch_steps = 0;
  size_t metrics_lines = 0;
  // The pretrained trunk the run started from ("": from scratch) and how many of its modules it
  // keeps frozen: the config's frozen_trunk_layers under a pretrained trunk, none from scratch
  // (randomly initialised layers are not worth keeping). A resumed run freezes what it froze,
  // so that its optimizer covers the parameters whose moments the checkpoint holds.
  std::string init_trunk = o.init_trunk.empty() ? std::string() : fs::absolute(o.init_trunk).string();
  int frozen_modules = o.init_trunk.empty() ? 0 : tc.frozen_trunk_layers;
  std::string warm_start = o.warm_start.empty() ? std::string() : fs::absolute(o.warm_start).string();
  if (resumed) {
    const nlohmann::json& t = resumed->info.trainer;
    step = resumed->info.step, epoch = resumed->info.epoch;
    try {
      batch_in_epoch = t.at("batch").get<int64_t>();
      metrics_lines = t.at("metrics_lines").get<size_t>();
      best_iou = t.at("best_val_iou").get<double>();
      best_epoch = t.at("best_epoch").get<int64_t>();
      epoch_loss_sum = t.at("epoch_loss_sum").get<double>();
      epoch_steps = t.at("epoch_steps").get<int64_t>();
      init_trunk = t.at("init_trunk").get<std::string>();
      frozen_modules = t.at("frozen_trunk_layers").get<int>();
      warm_start = t.value("warm_start", std::string());
    } catch (const nlohmann::json::exception&) {
      throw Error(last.string() + ": its trainer metadata is missing or malformed (not written by nvs train)");
    }
  }

  const int B = tc.batch, V = config.views;
  // A model too large for the device fails here, before any work: say what to change.
  std::unique_ptr<model::NvsModel> model_holder;
  try {
    model_holder = std::make_unique<model::NvsModel>(ctx, config, B, tc.seen_views);
  } catch (const OutOfDeviceMemory& e) {
    throw Error(std::string(e.what()) + " (the model at batch " + std::to_string(B) + " does not fit " + ctx.profile().name +
                "'s memory; a smaller --batch, or a smaller preset, may)");
  }
  model::NvsModel& net = *model_holder;
  const size_t frozen = model::freeze_trunk(net.parameters(), frozen_modules);
  std::vector<std::pair<Tensor, Tensor>> trained;
  for (model::Parameter* q : net.parameters())
    if (q->trainable) trained.emplace_back(q->value, q->grad);
  kernels::Optimizer adam(ctx, tc.optimizer.kernel(), trained);
  {  // NVS-Net's own layers at their rate (training.optimizer.nvs_net_lr_scale); slots follow `trained`
    size_t i = 0;
    for (model::Parameter* q : net.parameters())
      if (q->trainable) {
        if (q->name.rfind(model::kNvsNetPrefix, 0) == 0) adam.slots()[i].lr_scale = float(tc.optimizer.nvs_net_lr_scale);
        ++i;
      }
  }
  const model::TrainingState state{net.parameters(), net.buffers(), net.counters(), adam.slots()};

  if (resumed) {
    model::restore_checkpoint(*resumed, state, config);
  } else {
    Recorder rec(ctx);
    model::initialize(rec, net.parameters(), tc.seed);
    model::initialize(rec, net.buffers(), tc.seed);
    rec.run();
  }
  if (!init_trunk.empty()) {
    std::string loaded;  // a resumed run's trunk, trained since, comes from its checkpoint
    if (!resumed) {
      const model::PretrainedTrunk p = model::load_trunk(o.init_trunk, net.parameters(), net.buffers(), net.counters(), config.trunk);
      loaded = ": " + std::to_string(p.tensors) + " tensors of " + p.source +
               (p.unused ? " (" + std::to_string(p.unused) + " past the trunk unused)" : "");
    }
    std::fprintf(stderr, "nvs train: pretrained trunk %s%s; its first %d modules frozen (%zu parameter tensors)\n", init_trunk.c_str(),
                 loaded.c_str(), frozen_modules, frozen);
  }
  if (!o.warm_start.empty() && !resumed) {
    const model::Checkpoint from = model::load_checkpoint(o.warm_start);
    model::TrainingState part;  // the reconstructor: all but NVS-Net
    auto reconstructor = [](const auto& list) {
      std::remove_cvref_t<decltype(list)> kept;
      for (auto* t : list)
        if (t->name.rfind(model::kNvsNetPrefix, 0) != 0) kept.push_back(t);
      return kept;
    };
    part.params = reconstructor(net.parameters()), part.buffers = reconstructor(net.buffers());
    part.counters = reconstructor(net.counters());
    model::restore_checkpoint(from, part, config, /*part=*/true);
    std::fprintf(stderr, "nvs train: warm start: %zu reconstructor tensors from %s (its step %lld); NVS-Net from its initialisation\n",
                 part.params.size() + part.buffers.size() + part.counters.size(), warm_start.c_str(),
                 static_cast<long long>(from.info.step));
  }
  MetricsLog metrics(o.out / "metrics.jsonl", metrics_lines);

  data::BatchOptions train_opts;
  train_opts.batch = B, train_opts.image_size = config.image_size, train_opts.seed = tc.seed, train_opts.threads = o.threads;
  data::BatchLoader train_loader(pointers(train_objects), train_opts);
  data::DeviceBatches train_batches(ctx, train_loader, B, V, config.image_size, config.voxel_dim);
  std::unique_ptr<data::BatchLoader> val_loader;
  std::unique_ptr<data::DeviceBatches> val_batches;
  if (!val_objects.empty()) {
    data::BatchOptions val_opts = train_opts;
    val_opts.shuffle = false, val_opts.drop_last = false, val_opts.augment.enabled = false;
    val_loader = std::make_unique<data::BatchLoader>(pointers(val_objects), val_opts);
    val_batches = std::make_unique<data::DeviceBatches>(ctx, *val_loader, B, V, config.image_size, config.voxel_dim);
  }
  Tensor pairs = nvs ? Tensor() : Tensor::empty(ctx, {B, 2, 3, config.image_size, config.image_size});
  const int64_t per_epoch = int64_t(train_loader.batches_per_epoch());

  auto kept_note = [&] {
    return fs::exists(last, ec) ? "; " + last.string() + " (the last checkpoint) is the last good state" : std::string("; no checkpoint was written");
  };
  // The state to continue from: the step done, the epoch and batch the next step is in.
  auto save = [&](const fs::path& path) {
    nlohmann::json t{{"batch", batch_in_epoch},         {"metrics_lines", metrics.lines()}, {"best_val_iou", best_iou},
                     {"best_epoch", best_epoch},        {"epoch_loss_sum", epoch_loss_sum}, {"epoch_steps", epoch_steps},
                     {"init_trunk", init_trunk},        {"frozen_trunk_layers", frozen_modules},
                     {"warm_start", warm_start}};
    try {
      model::save_checkpoint(path, state, {step, epoch, config, t}, /*finite_only=*/true);
    } catch (const Error& e) {
      throw Error("step " + std::to_string(step) + ": " + e.what() + "; stopped" + kept_note());
    }
  };
  TrainResult result;
  auto finish = [&](bool stopped) {
    result.stopped = stopped;
    result.steps = step, result.epochs = epoch, result.best_val_iou = best_iou, result.best_epoch = best_epoch;
    result.seconds = seconds_since(started);
    return result;
  };
  const std::string preset_name = resumed      ? "the run's " + model::to_json(config).at("mode").get<std::string>() + " model"
                                  : o.preset.empty() ? model::default_preset_for(ctx.profile().type)
                                                     : o.preset;
  std::fprintf(stderr, "nvs train: %s, %zu training and %zu validation objects, batch %d, %lld steps an epoch%s\n", preset_name.c_str(), train_objects.size(),
               val_objects.size(), B, static_cast<long long>(per_epoch),
               resumed ? (", resumed at step " + std::to_string(step)).c_str() : "");

  if (o.max_steps > 0 && step >= o.max_steps) return finish(true);
  Recorder rec(ctx);
  while (epoch < tc.epochs) {
    const auto epoch_start = Clock::now();
    int64_t session_steps = 0;  // of this epoch, in this session (a resumed epoch's rate counts these)
    train_batches.start_epoch(uint64_t(epoch), size_t(batch_in_epoch));
    cli::Progress bar("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(tc.epochs), size_t(per_epoch));
    auto window_start = Clock::now();
    int64_t window_steps = 0;
    while (const data::DeviceBatches::Slot* slot = train_batches.next()) {
      // Base views (3d-nvs) or view pairs (pix2vox) of this step: from (seed, step) alone.
      data::SeededRandom draw(data::mix_seed({tc.seed, kViewStream, uint64_t(step)}));
      std::vector<int> first(size_t(B), 0), second(size_t(B), 0);
      model::SeenViews seen(size_t(B), {0});
      const int seen_count = tc.seen_views > 1 ? 1 + int(draw.below(uint64_t(tc.seen_views))) : 1;
      for (int b = 0; b < B; ++b) {
        if (nvs) {
          seen[size_t(b)] = draw_seen_views(draw, V, seen_count);
        } else {
          first[size_t(b)] = int(draw.below(uint64_t(V)));
          second[size_t(b)] = (first[size_t(b)] + 1 + int(draw.below(uint64_t(V - 1)))) % V;
        }
      }
      if (!nvs) gather_pairs(rec, slot->images, first, second, pairs);
      net.record_step(rec, nvs ? slot->images : pairs, slot->voxels, seen);
      adam.step(rec, step + 1);
      rec.run();
      const float loss = net.loss().download()[0], grad_norm = std::sqrt(adam.grad_sumsq().download()[0]);
      if (!std::isfinite(loss) || !std::isfinite(grad_norm))
        throw Error("step " + std::to_string(step + 1) + ": the " +
                    (std::isfinite(loss) ? "gradient norm is " + std::to_string(grad_norm) : "loss is " + std::to_string(loss)) +
                    "; first non-finite tensor: " + first_non_finite(net) + "; stopped without saving" + kept_note());
      ++step, ++batch_in_epoch, ++window_steps, ++epoch_steps, ++session_steps;
      epoch_loss_sum += loss;
      const double rate = double(window_steps * B) / std::max(1e-9, seconds_since(window_start));
      char figures[96];
      std::snprintf(figures, sizeof figures, "loss %.4f %.2f samples/s", double(loss), rate);
      bar.update(size_t(batch_in_epoch), figures);
      if (step % tc.log_every == 0) {
        metrics.append({{"step", step}, {"epoch", epoch}, {"loss", loss}, {"grad_norm", grad_norm}, {"samples_per_s", rate}});
        window_start = Clock::now(), window_steps = 0;
      }
      const bool halt = stop || (o.max_steps > 0 && step >= o.max_steps);
      if (halt || (o.checkpoint_every > 0 && step % o.checkpoint_every == 0 && batch_in_epoch < per_epoch)) save(last);
      if (halt) return finish(true);  // a halt on the epoch's last batch resumes at its validation
    }
    bar.finish();

    // End of the epoch: validation, its metrics line, then the checkpoints that count it.
    const double mean_loss = epoch_steps ? epoch_loss_sum / double(epoch_steps) : 0.0;
    nlohmann::ordered_json line{{"step", step}, {"epoch", epoch}, {"loss", mean_loss}, {"epoch_loss", mean_loss},
                        {"samples_per_s", double(session_steps * B) / std::max(1e-9, seconds_since(epoch_start))}};  // training alone
    bool improved = false;
    if (val_batches) {
      const Validation v = validate(ctx, net, *val_batches, pairs, stop);
      if (stop) {  // resumes at this validation: the epoch's batches are done
        save(last);
        return finish(true);
      }
      line.update(v.to_json(config.mode));
      improved = v.selected[kReportedThreshold] > best_iou;
      if (improved) best_iou = v.selected[kReportedThreshold], best_epoch = epoch;
    }
    line["seconds"] = seconds_since(epoch_start);
    metrics.append(line);
    std::fprintf(stderr, "epoch %lld/%d: loss %.4f", static_cast<long long>(epoch + 1), tc.epochs, mean_loss);
    if (line.contains("val_iou")) std::fprintf(stderr, ", val IoU %.4f%s", line["val_iou"].get<double>(), improved ? " (best)" : "");
    std::fprintf(stderr, ", %.2f samples/s, %.0f s\n", line["samples_per_s"].get<double>(), line["seconds"].get<double>());
    ++epoch, batch_in_epoch = 0, epoch_loss_sum = 0, epoch_steps = 0;
    save(last);
    if (improved || !val_batches) save(best);
  }
  return finish(false);
}

}  // namespace nvs::train
