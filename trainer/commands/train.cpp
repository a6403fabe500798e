// `nvs train`: trains the 3D-NVS model (or the pix2vox baseline) on a dataset into a run
// directory (trainer/train/trainer.hpp says what it holds). Ctrl-C finishes the step in
// flight, saves RUN/last.safetensors and exits with status 130; --resume continues from there.
#include <csignal>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "engine/context.hpp"
#include "trainer/train/trainer.hpp"

namespace nvs::cli {

namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_interrupt(int) {
  g_stop = true;
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process at once
}

}  // namespace

void add_train(CLI::App& app, Common& common) {
  auto* cmd = app.add_subcommand("train", "Train the model on a dataset (nvs data make writes one)");
  auto o = std::make_shared<train::TrainOptions>();
  auto epochs = std::make_shared<int>(0), batch = std::make_shared<int>(0);
  auto lr = std::make_shared<double>(0);
  auto seed = std::make_shared<uint64_t>(0);
  cmd->add_option("--data", o->data, "Dataset: a store from nvs data make, R2N2's folders, ...")->required();
  cmd->add_option("--preset", o->preset, "small, paper, pix2vox or a config file (default: small on CPU devices, paper on GPUs)");
  cmd->add_option("--out", o->out, "Run directory (config.json, metrics.jsonl, last/best.safetensors)")->default_val("runs/train");
  auto* e = cmd->add_option("--epochs", *epochs, "Epochs (default: the preset's)")->check(CLI::PositiveNumber);
  auto* b = cmd->add_option("--batch", *batch, "Objects per step (default: the preset's)")->check(CLI::PositiveNumber);
  auto* l = cmd->add_option("--lr", *lr, "Adam's learning rate (default: the preset's)")->check(CLI::PositiveNumber);
  auto* s = cmd->add_option("--seed", *seed, "Seed of the initialisation, shuffle, augmentation and view draws");
  cmd->add_flag("--resume", o->resume, "Continue the run in --out from its last.safetensors");
  cmd->add_option("--init-trunk", o->init_trunk,
                  "A new run's trunk from a VGG converted by scripts/convert_vgg16.py, its first training.frozen_trunk_layers "
                  "modules frozen (default: from scratch, nothing frozen)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--warm-start", o->warm_start,
                  "A new run's reconstructor (all but NVS-Net) from another run's checkpoint of the same model, e.g. a pix2vox "
                  "run's best.safetensors")
      ->check(CLI::ExistingFile);
  cmd->add_option("--checkpoint-every", o->checkpoint_every, "Steps between checkpoints (also at every epoch's end)")
      ->default_val(50)
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-steps", o->max_steps, "Stop, saved and resumable, after this many steps in all (0: no limit)")
      ->default_val(0)
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--device", common.device, "Device: index or part of its name (default: $NVS_DEVICE, then automatic)");
  cmd->callback([o, e, b, l, s, epochs, batch, lr, seed, &common] {
    if (*e) o->epochs = *epochs;
    if (*b) o->batch = *batch;
    if (*l) o->lr = *lr;
    if (*s) o->seed = *seed;
    ContextOptions opts;
    opts.device = common.device;
    Context ctx(opts);
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
    const train::TrainResult r = train::train(ctx, *o, g_stop);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    std::printf("%s after %lld steps (%lld epochs done) in %.0f s", r.stopped ? "stopped" : "trained", static_cast<long long>(r.steps),
                static_cast<long long>(r.epochs), r.seconds);
    if (r.best_epoch >= 0) std::printf("; best validation IoU %.4f at epoch %lld", r.best_val_iou, static_cast<long long>(r.best_epoch + 1));
    std::printf("\n%s\n", (o->out / (r.stopped ? "last.safetensors" : "best.safetensors")).c_str());
    if (r.stopped) {
      std::printf("continue with: nvs train --data %s --out %s --resume\n", o->data.c_str(), o->out.c_str());
      if (g_stop) throw CLI::RuntimeError(130);
    }
  });
}

}  // namespace nvs::cli
