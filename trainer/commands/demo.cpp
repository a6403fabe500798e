// `nvs demo`: the whole system on a small generated dataset, as the commands a user would type:
// data make, a Pix2Vox-style reconstructor trained first (the pix2vox preset), 3D-NVS trained
// from it (--warm-start), nvs eval against the baselines; each step is this binary run as that
// command, printed before it runs, so the demo shows how to do each step by hand. Run again, it
// continues: complete objects are kept, finished runs are not retrained, an interrupted run resumes.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "engine/error.hpp"

namespace nvs::cli {

namespace fs = std::filesystem;

namespace {

struct DemoArgs {
  std::string out = "runs/demo";
  int per_category = 10, pix2vox_epochs = 5, epochs = 1, bases = 2;
};

// Runs this binary with `args`, as the printed command line; a failure stops the demo with the
// step's own exit status (130 after Ctrl-C, which the step saw too).
void step(const std::vector<std::string>& args) {
  std::string line = "$ nvs";
  for (const std::string& a : args) line += " " + a;
  std::printf("\n%s\n", line.c_str());
  std::fflush(stdout);
  std::vector<char*> argv{const_cast<char*>("nvs")};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // Ctrl-C reaches the step too (one process group): the step saves and exits 130, and the
  // demo, which ignores the signal meanwhile, stops with that status.
  void (*const previous)(int) = std::signal(SIGINT, SIG_IGN);
  const pid_t pid = fork();
  if (pid < 0) throw Error("demo: cannot start a step: fork failed");
  if (pid == 0) {
    std::signal(SIGINT, SIG_DFL);  // an ignored signal would stay ignored across exec
    execv("/proc/self/exe", argv.data());
    std::perror("nvs demo: exec /proc/self/exe");
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error("demo: lost a step: waitpid failed");
  std::signal(SIGINT, previous);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (code != 0) {
    std::fprintf(stderr, "nvs demo: stopped: the step above exited with %d; run nvs demo again to continue\n", code);
    throw CLI::RuntimeError(code);
  }
}

// A finished run is kept; an interrupted one resumes; a new one starts.
std::vector<std::string> train_args(const fs::path& run, std::vector<std::string> args) {
  std::error_code ec;
  if (fs::exists(run / "last.safetensors", ec)) args.push_back("--resume");
  return args;
}

void demo(const DemoArgs& a, const std::string& device) {
  const fs::path root = a.out, data = root / "data", pix2vox = root / "pix2vox", nvs = root / "3d-nvs";
  std::vector<std::string> dev;
  if (!device.empty()) dev = {"--device", device};
  auto with = [&](std::vector<std::string> v) {
    v.insert(v.end(), dev.begin(), dev.end());
    return v;
  };
  std::printf("nvs demo: %d objects of each of the 13 categories in %s; a Pix2Vox-style reconstructor (%d epochs), then 3D-NVS from it "
              "(%d epoch%s), evaluated on the test split\n",
              a.per_category, root.c_str(), a.pix2vox_epochs, a.epochs, a.epochs == 1 ? "" : "s");
  step(with({"data", "make", "--out", data.string(), "--per-category", std::to_string(a.per_category), "--size", "64"}));
  step(with(train_args(pix2vox, {"train", "--data", data.string(), "--preset", "pix2vox", "--out", pix2vox.string(), "--epochs",
                                 std::to_string(a.pix2vox_epochs), "--batch", "8", "--lr", "1e-3"})));
  std::vector<std::string> t = train_args(nvs, {"train", "--data", data.string(), "--preset", "small", "--out", nvs.string(), "--epochs",
                                                std::to_string(a.epochs)});
  if (t.back() != "--resume") t.insert(t.end(), {"--warm-start", (pix2vox / "best.safetensors").string()});
  step(with(t));
  step(with({"eval", "--run", nvs.string(), "--pix2vox", pix2vox.string(), "--data", data.string(), "--bases", std::to_string(a.bases)}));
}

}  // namespace

void add_demo(CLI::App& app, Common& common) {
  auto* cmd = app.add_subcommand("demo", "The whole system on a small generated dataset: data, training, evaluation, the table");
  auto a = std::make_shared<DemoArgs>();
  cmd->add_option("--out", a->out, "Directory of the demo's dataset, runs and report")->default_val("runs/demo");
  cmd->add_option("--per-category", a->per_category, "Generated objects per category")->default_val(10)->check(CLI::Range(4, 100000));
  cmd->add_option("--pix2vox-epochs", a->pix2vox_epochs, "Epochs of the Pix2Vox-style reconstructor")->default_val(5)->check(CLI::PositiveNumber);
  cmd->add_option("--epochs", a->epochs, "Epochs of 3D-NVS from it")->default_val(1)->check(CLI::PositiveNumber);
  cmd->add_option("--bases", a->bases, "Base views per test object in the evaluation (0: all)")->default_val(2)->check(CLI::NonNegativeNumber);
  cmd->add_option("--device", common.device, "Device: index or part of its name (default: $NVS_DEVICE, then automatic)");
  cmd->callback([a, &common] { demo(*a, common.device); });
}

}  // namespace nvs::cli
