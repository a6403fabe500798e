// `nvs eval`: a trained 3D-NVS model on a split of a dataset against the baselines of the paper
// (DESIGN.md section 7): the JSON of every number, report.md and its figures, and the table on
// stdout. The threshold IoU is reported at is chosen on the validation split (or given), never
// on the split evaluated. With --pix3d, the paper's real-image experiment: Pix3D's photographs
// at the views they map to (pix3d_views.hpp), every selector choosing among the available ones.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "engine/context.hpp"
#include "engine/error.hpp"
#include "progress.hpp"
#include "trainer/data/file_io.hpp"
#include "trainer/data/pix3d_views.hpp"
#include "trainer/eval/evaluate.hpp"
#include "trainer/eval/figures.hpp"
#include "trainer/eval/report.hpp"
#include "trainer/eval/summary.hpp"
#include "trainer/model/checkpoint.hpp"

namespace nvs::cli {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
void on_interrupt(int) { g_stop = true; }

struct EvalArgs {
  std::string run, checkpoint, pix2vox, data, pix3d, split = "test", out, json;
  int bases = 0, samples = 4, views = 0;
  double threshold = 0;
};

// A run directory's best checkpoint (its last when it kept no best), or the file itself.
fs::path checkpoint_of(const std::string& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return path;
  for (const char* name : {"best.safetensors", "last.safetensors"})
    if (fs::exists(fs::path(path) / name, ec)) return fs::path(path) / name;
  throw Error(path + ": no best.safetensors or last.safetensors (not a run directory of nvs train)");
}

std::string mode_of(const model::ModelConfig& c) { return model::to_json(c).at("mode").get<std::string>(); }

struct LoadedModel {
  model::Checkpoint ckpt;
  std::unique_ptr<model::NvsModel> net;
};

// The model of a checkpoint, in `want` mode, at `batch` (0: the batch it trained at), built to
// fuse up to `max_seen` seen views with each candidate.
LoadedModel load(Context& ctx, const fs::path& path, model::Mode want, int batch, int max_seen = 1) {
  LoadedModel m{model::load_checkpoint(path), nullptr};
  const model::ModelConfig& c = m.ckpt.info.config;
  if (batch == 0) batch = c.training.batch;
  if (c.mode != want)
    throw Error(path.string() + ": a " + mode_of(c) + " model; " +
                (want == model::Mode::Nvs ? "--run/--checkpoint takes a 3d-nvs model (a pix2vox one goes to --pix2vox)"
                                          : "--pix2vox takes a pix2vox model"));
  if (max_seen >= c.views)
    throw Error(path.string() + ": --views " + std::to_string(max_seen + 1) + " but the model has " + std::to_string(c.views) + " views");
  m.net = std::make_unique<model::NvsModel>(ctx, c, batch, max_seen);
  model::restore_checkpoint(m.ckpt, {m.net->parameters(), m.net->buffers(), m.net->counters(), {}}, c);
  return m;
}

std::string describe(const LoadedModel& m) {
  return m.ckpt.path.string() + " (" + mode_of(m.ckpt.info.config) + ", step " + std::to_string(m.ckpt.info.step) + ", epoch " +
         std::to_string(m.ckpt.info.epoch) + ")";
}

void evaluate(const EvalArgs& a, const std::string& device) {
  if (a.run.empty() == a.checkpoint.empty()) throw Error("eval: give the model as one of --run RUN or --checkpoint CKPT");
  if (a.data.empty() == a.pix3d.empty()) throw Error("eval: give the images as one of --data DIR or --pix3d DIR");
  if (!a.pix3d.empty() && !a.pix2vox.empty()) throw Error("eval: --pix2vox compares fixed view pairs, which Pix3D's photographs do not cover; not with --pix3d");
  if (!a.pix3d.empty() && a.views) throw Error("eval: --views takes views one at a time from all of an object's views; Pix3D's photographs cover a few; not with --pix3d");
  if (a.views == 1) throw Error("eval: --views 1: sequential selection takes at least 2 views (the base and one more)");
  const data::Split split = data::parse_split(a.split);
  const fs::path ckpt_path = checkpoint_of(a.run.empty() ? a.checkpoint : a.run);
  const fs::path out = !a.out.empty() ? fs::path(a.out) : !a.run.empty() ? fs::path(a.run) / "eval" : fs::path("eval");
  const fs::path json_path = a.json.empty() ? out / "eval.json" : fs::path(a.json);
  std::optional<size_t> threshold;
  if (a.threshold != 0) {
    for (size_t t = 0; t < eval::kThresholds.size(); ++t)
      if (std::abs(double(eval::kThresholds[t]) - a.threshold) < 1e-6) threshold = t;
    if (!threshold) throw Error("--threshold " + std::to_string(a.threshold) + ": not one of the protocol's 0.2, 0.3, 0.4, 0.5");
  }

  ContextOptions opts;
  opts.device = device;
  Context ctx(opts);
  LoadedModel nvs = load(ctx, ckpt_path, model::Mode::Nvs, 0, std::max(1, a.views - 1));
  const model::ModelConfig& config = nvs.ckpt.info.config;
  const int B = nvs.net->batch();
  std::optional<LoadedModel> p2v;
  if (!a.pix2vox.empty()) {
    p2v = load(ctx, checkpoint_of(a.pix2vox), model::Mode::Pix2Vox, B);
    const model::ModelConfig& pc = p2v->ckpt.info.config;
    if (pc.views != config.views || pc.image_size != config.image_size || pc.voxel_dim != config.voxel_dim)
      throw Error(p2v->ckpt.path.string() + ": its views, image size or voxels (" + std::to_string(pc.views) + ", " +
                  std::to_string(pc.image_size) + " px, " + std::to_string(pc.voxel_dim) + "^3) differ from the 3d-nvs model's (" +
                  std::to_string(config.views) + ", " + std::to_string(config.image_size) + " px, " + std::to_string(config.voxel_dim) + "^3)");
  }
  const data::Dataset dataset = data::Dataset::open(a.pix3d.empty() ? a.data : a.pix3d);
  if (!a.pix3d.empty() && dataset.layout() != "pix3d") throw Error(a.pix3d + ": not a Pix3D dataset (no pix3d.json)");
  if (a.pix3d.empty() && dataset.view_count() < config.views)
    throw Error(a.data + ": objects have " + std::to_string(dataset.view_count()) + " views; the model (" + ckpt_path.string() +
                ") chooses among " + std::to_string(config.views));
  const std::span<const data::View> views = data::view_set(24).first(size_t(config.views));
  fs::create_directories(out);
  std::optional<data::Pix3dViews> pix3d;
  if (!a.pix3d.empty()) {
    pix3d = data::prepare_pix3d_views(dataset, config.views, config.image_size, config.voxel_dim, out / "pix3d-views");
    std::fprintf(stderr, "eval: pix3d: %zu photographs of %zu 3D models at %d views (left out: %zu at a view taken already, %zu model(s) seen from one view only)\n",
                 pix3d->photographs, pix3d->objects.size(), config.views, pix3d->same_view, pix3d->single_view);
    if (pix3d->objects.empty()) throw Error(a.pix3d + ": no 3D model has photographs at two different views of the model's " + std::to_string(config.views));
  }
  const std::vector<data::ObjectEntry> objects = pix3d ? pix3d->objects : dataset.split_with_views(split, config.views);
  if (objects.empty()) throw Error(a.data + ": the " + a.split + " split has no objects");
  auto pointers = [](const std::vector<data::ObjectEntry>& v) {
    std::vector<const data::ObjectEntry*> p;
    for (const data::ObjectEntry& e : v) p.push_back(&e);
    return p;
  };
  std::signal(SIGINT, on_interrupt);

  // A pass over `total` objects under a progress bar; `pass(progress)` gets the bar's callback.
  auto with_progress = [](const std::string& label, size_t total, auto pass) {
    Progress bar(label, total);
    auto r = pass([&](size_t done, size_t) { bar.update(done); });
    bar.finish();
    if (g_stop) throw Error("eval: interrupted; nothing written");
    return r;
  };
  auto run = [&](const std::vector<data::ObjectEntry>& objs, const std::string& label, int samples) {
    return with_progress(label, objs.size(), [&](auto progress) {
      eval::RecordOptions ro;
      ro.bases = a.bases, ro.samples = samples, ro.progress = progress;
      return eval::record(ctx, *nvs.net, p2v ? p2v->net.get() : nullptr, pointers(objs), config.image_size, config.voxel_dim, ro, g_stop);
    });
  };
  std::string threshold_source = "given by --threshold";
  if (!threshold && pix3d) {
    threshold = 1, threshold_source = "0.3: Pix3D has no validation split";
  } else if (!threshold) {
    const std::vector<data::ObjectEntry> val = dataset.split_with_views(data::Split::Val, config.views);
    if (val.empty() || split == data::Split::Val) {
      threshold = 1, threshold_source = split == data::Split::Val ? "0.3: the validation split is the one evaluated" : "0.3: no validation split";
    } else {
      threshold = eval::best_threshold(run(val, "eval: val (threshold)", 0).objects);
      threshold_source = "best for 3d-nvs on the " + std::to_string(val.size()) + " validation objects";
    }
  }
  const std::string split_name = pix3d ? "pix3d" : a.split;
  const eval::Records records = run(objects, "eval: " + split_name, a.samples);
  eval::SummaryOptions so;
  so.split = split_name, so.threshold = *threshold, so.pix2vox = p2v.has_value();
  nlohmann::ordered_json summary = eval::summarize(records.objects, views, so);
  std::string data_line = a.data;
  if (pix3d) {
    summary["pix3d"] = {{"photographs", pix3d->photographs}, {"same_view_left_out", pix3d->same_view}, {"single_view_models_left_out", pix3d->single_view}};
    data_line = a.pix3d + " (" + std::to_string(pix3d->photographs) + " photographs of " + std::to_string(pix3d->objects.size()) +
                " 3D models at the views they map to; each selector chooses among a model's available views)";
  }

  if (a.views) {
    eval::SequenceOptions sq;
    sq.bases = a.bases, sq.views = a.views, sq.threshold = *threshold;
    const std::vector<eval::SequenceRecord> seq =
        with_progress("eval: sequential, " + std::to_string(a.views) + " views", objects.size(), [&](auto progress) {
          sq.progress = progress;
          return eval::record_sequences(ctx, *nvs.net, pointers(objects), config.image_size, config.voxel_dim, sq, g_stop);
        });
    summary["sequential"] = eval::summarize_sequences(seq, eval::kThresholds[*threshold], sq.draws);
  }

  eval::ReportInfo info{describe(nvs), p2v ? describe(*p2v) : "", data_line, threshold_source, {}};
  data::write_png(eval::rank_curve_figure(summary), out / "rank_curve.png");
  data::write_png(eval::view_choice_figure(summary, views), out / "view_choice.png");
  info.figures = {"rank_curve.png", "view_choice.png"};
  if (summary.contains("sequential")) {
    data::write_png(eval::sequential_figure(summary), out / "sequential.png");
    info.figures.push_back("sequential.png");
  }
  if (!records.samples.empty()) {
    data::write_png(eval::sample_rows_figure(ctx, records.samples, views, eval::kThresholds[*threshold]), out / "samples.png");
    info.figures.push_back("samples.png");
  }
  const std::string md = eval::report_markdown(summary, info);
  data::write_file_atomically(out / "report.md", md);
  data::write_file_atomically(json_path, summary.dump(2) + "\n");
  std::cout << md.substr(0, md.find("\n## IoU against"));
  std::printf("\nreport: %s (figures beside it); numbers: %s\n", (out / "report.md").c_str(), json_path.c_str());
}

}  // namespace

void add_eval(CLI::App& app, Common& common) {
  auto* cmd = app.add_subcommand("eval", "Evaluate a trained model against the baselines: table, report.md, figures, JSON");
  auto a = std::make_shared<EvalArgs>();
  cmd->add_option("--run", a->run, "A run directory of nvs train (its best.safetensors)");
  cmd->add_option("--checkpoint", a->checkpoint, "A 3d-nvs checkpoint")->check(CLI::ExistingFile);
  cmd->add_option("--data", a->data, "Dataset (nvs data make's store, R2N2's folders)");
  cmd->add_option("--pix3d", a->pix3d, "Pix3D (its directory or pix3d.json): real photographs at the views they map to, instead of --data");
  cmd->add_option("--split", a->split, "train, val or test")->default_val("test");
  cmd->add_option("--out", a->out, "Report directory (default: RUN/eval, or eval)");
  cmd->add_option("--json", a->json, "The numbers as JSON (default: OUT/eval.json)");
  cmd->add_option("--pix2vox", a->pix2vox, "A pix2vox run or checkpoint, for the pix2vox-fixed comparison");
  cmd->add_option("--bases", a->bases, "Base views per object, a fixed sample (default 0: every view)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--threshold", a->threshold, "Report IoU at this threshold (default: the best on the validation split)");
  cmd->add_option("--samples", a->samples, "Sample rows in samples.png")->default_val(4)->check(CLI::NonNegativeNumber);
  cmd->add_option("--views", a->views, "Sequential selection too: N views, taken one at a time from each base (IoU against 1..N views)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--device", common.device, "Device: index or part of its name (default: $NVS_DEVICE, then automatic)");
  cmd->callback([a, &common] { evaluate(*a, common.device); });
}

}  // namespace nvs::cli
