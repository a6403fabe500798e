// `nvs select` and `nvs reconstruct`: a trained checkpoint at test time (DESIGN.md section 5).
// select: NVS-Net's p over the views from one image, and the view it picks; reconstruct: the
// two-view reconstruction of a pair of images, as binvox, and a preview of it. Images are
// prepared as the validation prepares them (no augmentation, the fixed white background,
// resized to the config's image size).
#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <span>
#include <vector>

#include "commands.hpp"
#include "engine/context.hpp"
#include "engine/error.hpp"
#include "trainer/data/augment.hpp"
#include "trainer/data/renderer.hpp"
#include "trainer/data/voxels.hpp"
#include "trainer/model/checkpoint.hpp"
#include "trainer/model/next_view_net.hpp"
#include "trainer/model/nvs_model.hpp"

namespace nvs::cli {

namespace fs = std::filesystem;
using namespace nvs::data;

namespace {

using Clock = std::chrono::steady_clock;

// The model's views: the first config.views entries of the view table (as `nvs train` reads a
// dataset's views, trainer/train/trainer.cpp).
std::span<const View> model_views(const model::Checkpoint& ckpt) {
  const std::span<const View> table = view_set(24);
  const size_t n = size_t(ckpt.info.config.views);
  if (n > table.size())
    throw Error(ckpt.path.string() + ": the model has " + std::to_string(n) + " views; the view table has " + std::to_string(table.size()));
  return table.first(n);
}

std::string mode_of(const model::Checkpoint& ckpt) { return model::to_json(ckpt.info.config).at("mode").get<std::string>(); }

// The validation's preparation (BatchLoader with augment.enabled false): composite onto the
// fixed background, resize, normalise; the seed draws nothing.
void prepare(const Image& image, int size, float* out) {
  AugmentOptions off;
  off.enabled = false;
  prepare_image_into(image, size, off, 0, out);
}

// Before the model runs, so that a typo in the output path costs no forward pass.
void check_writable(const fs::path& path) {
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(path.string() + ": cannot write (no such directory " + dir.string() + ")");
  if (::access(dir.c_str(), W_OK) != 0) throw Error(path.string() + ": cannot write (directory " + dir.string() + " is not writable)");
  if (fs::is_directory(path, ec)) throw Error(path.string() + ": cannot write (it is a directory)");
}

// --views KA KB: indices of the model's views, parsed here so that a bad one is a one-line error.
std::vector<int> parse_views(const std::vector<std::string>& args, size_t views) {
  if (args.size() != 2) throw Error("--views: " + std::to_string(args.size()) + " given; two view indices expected (KA KB)");
  std::vector<int> out;
  for (const std::string& a : args) {
    int v = -1;
    auto [end, ec] = std::from_chars(a.data(), a.data() + a.size(), v);
    if (ec != std::errc() || end != a.data() + a.size() || v < 0 || size_t(v) >= views)
      throw Error("--views: '" + a + "' is not a view index of the model (0 to " + std::to_string(views - 1) + ")");
    out.push_back(v);
  }
  return out;
}

struct SelectArgs {
  std::string checkpoint, image;
  bool json = false;
};

void select(const SelectArgs& a, const std::string& device) {
  const model::Checkpoint ckpt = model::load_checkpoint(a.checkpoint);
  const std::span<const View> views = model_views(ckpt);
  const Image image = read_image(a.image);
  ContextOptions opts;
  opts.device = device;
  Context ctx(opts);
  auto net = model::NextViewNet::from_checkpoint(ctx, ckpt, 1);
  const int size = net->image_size();
  std::vector<float> prepared(3 * size_t(size) * size_t(size));
  prepare(image, size, prepared.data());
  const Tensor input = Tensor::empty(ctx, {1, 3, size, size});

  // The first run compiles the pipelines (seconds on lavapipe); the second is the time taken.
  std::vector<float> p;
  double ms = 0;
  for (int run = 0; run < 2; ++run) {
    const auto t0 = Clock::now();
    input.upload(prepared);
    Recorder rec(ctx);
    net->record_forward(rec, input);
    rec.run();
    p = net->probabilities().download();
    ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }
  std::vector<int> ranking(p.size());
  std::iota(ranking.begin(), ranking.end(), 0);
  std::stable_sort(ranking.begin(), ranking.end(), [&](int x, int y) { return p[size_t(x)] > p[size_t(y)]; });
  const int chosen = ranking.front();
  const View& cv = views[size_t(chosen)];

  if (a.json) {
    nlohmann::json j{{"probabilities", p},
                     {"ranking", ranking},
                     {"chosen", {{"index", chosen}, {"azimuth", cv.azimuth}, {"elevation", cv.elevation}, {"p", p[size_t(chosen)]}}},
                     {"ms", ms}};
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("select: %s (%s, step %lld), %s (%dx%d, prepared at %d px)\n", a.checkpoint.c_str(), mode_of(ckpt).c_str(),
              static_cast<long long>(ckpt.info.step), a.image.c_str(), image.width, image.height, size);
  std::printf("rank  view  azimuth  elevation         p\n");
  for (size_t r = 0; r < ranking.size(); ++r) {
    const int v = ranking[r];
    std::printf("%4zu  %4d  %7.0f  %9.0f  %8.6f\n", r + 1, v, double(views[size_t(v)].azimuth), double(views[size_t(v)].elevation),
                double(p[size_t(v)]));
  }
  std::printf("chosen: view %d (azimuth %.0f, elevation %.0f), p = %.6f\n", chosen, double(cv.azimuth), double(cv.elevation),
              double(p[size_t(chosen)]));
  std::printf("time: %.2f ms (upload of the image, NVS-Net's forward on %s and the download of p, after a warm-up run)\n", ms,
              ctx.profile().name.c_str());
}

struct ReconstructArgs {
  std::string checkpoint, out, png;
  std::vector<std::string> images, views;
  float threshold = 0.3f;
};

// The grid's cubes from four 3/4 views (elevation 30, the azimuths between the model's),
// side by side on white.
Image preview(Context& ctx, const VoxelGrid& grid) {
  constexpr int kTile = 256;
  const std::array<View, 4> around{{{45, 30}, {135, 30}, {225, 30}, {315, 30}}};
  Image sheet = make_image(kTile * int(around.size()), kTile);
  std::fill(sheet.rgba.begin(), sheet.rgba.end(), uint8_t(255));
  if (grid.count() == 0) return sheet;  // nothing at or above the threshold: nothing to draw
  RenderOptions ro;
  ro.size = kTile;
  Renderer renderer(ctx, ro);
  const std::vector<Image> tiles = renderer.render(voxel_mesh(grid), around, "the voxel preview");
  for (size_t t = 0; t < tiles.size(); ++t) paste_on_white(sheet, tiles[t], int(t) * kTile, 0);
  return sheet;
}

void reconstruct(const ReconstructArgs& a, const std::string& device) {
  if (a.images.size() != 2) throw Error("--images: " + std::to_string(a.images.size()) + " given; two images expected (A.png B.png)");
  check_writable(a.out);
  if (!a.png.empty()) check_writable(a.png);
  const model::Checkpoint ckpt = model::load_checkpoint(a.checkpoint);
  const std::span<const View> views = model_views(ckpt);
  const std::vector<int> k = parse_views(a.views, views.size());
  // Pix2Vox mode: the reconstructor alone, two views, pair 1 = the fusion of views 0 and 1. A
  // 3d-nvs checkpoint's NVS-Net stays in the file.
  model::ModelConfig config = ckpt.info.config;
  config.mode = model::Mode::Pix2Vox;
  const int size = config.image_size, dim = config.voxel_dim;
  std::vector<float> prepared(2 * 3 * size_t(size) * size_t(size));
  for (size_t i = 0; i < 2; ++i) prepare(read_image(a.images[i]), size, prepared.data() + i * prepared.size() / 2);

  ContextOptions opts;
  opts.device = device;
  Context ctx(opts);
  model::NvsModel net(ctx, config, 1);
  model::restore_checkpoint(ckpt, {net.parameters(), net.buffers(), net.counters(), {}}, config, /*part=*/true);
  net.set_training(false);
  const Tensor input = Tensor::empty(ctx, {1, 2, 3, size, size});
  input.upload(prepared);
  Recorder rec(ctx);
  net.record_forward(rec, input, std::vector<int>{0});
  rec.run();
  const std::vector<float> v = net.reconstructions().download();

  // Cells in x, y, z order, as the targets the model trained on (voxels.hpp); the unit cube, as
  // the dataset's own model.binvox files and `nvs voxelize` of a normalised mesh write it.
  VoxelGrid grid = VoxelGrid::empty(dim);
  const size_t S = grid.occupied.size();
  for (size_t i = 0; i < S; ++i) grid.occupied[i] = v[S + i] >= a.threshold ? 1 : 0;
  write_binvox(grid, a.out);
  std::printf("reconstruct: %s (%s, step %lld): views %d (azimuth %.0f, elevation %.0f) and %d (azimuth %.0f, elevation %.0f)\n",
              a.checkpoint.c_str(), mode_of(ckpt).c_str(), static_cast<long long>(ckpt.info.step), k[0], double(views[size_t(k[0])].azimuth),
              double(views[size_t(k[0])].elevation), k[1], double(views[size_t(k[1])].azimuth), double(views[size_t(k[1])].elevation));
  std::printf("%s: %d^3, %zu occupied (%.1f%%) at threshold %.2f\n", a.out.c_str(), dim, grid.count(),
              100.0 * double(grid.count()) / double(S), double(a.threshold));
  if (!a.png.empty()) {
    write_png(preview(ctx, grid), a.png);
    std::printf("%s: preview from azimuths 45, 135, 225, 315 at elevation 30%s\n", a.png.c_str(),
                grid.count() == 0 ? " (empty: no voxel at or above the threshold)" : "");
  }
}

}  // namespace

void add_select(CLI::App& app, Common& common) {
  auto* cmd = app.add_subcommand("select", "Pick the next view for an image with a trained checkpoint's NVS-Net");
  auto a = std::make_shared<SelectArgs>();
  cmd->add_option("--checkpoint", a->checkpoint, "A 3d-nvs checkpoint (RUN/best.safetensors of nvs train)")->required();
  cmd->add_option("--image", a->image, "The base view: an RGBA PNG as nvs data make writes (any size; resized to the model's)")->required();
  cmd->add_flag("--json", a->json, "Print one JSON object: probabilities, ranking, chosen {index, azimuth, elevation, p}, ms");
  cmd->add_option("--device", common.device, "Device: index or part of its name (default: $NVS_DEVICE, then automatic)");
  cmd->callback([a, &common] { select(*a, common.device); });
}

void add_reconstruct(CLI::App& app, Common& common) {
  auto* cmd = app.add_subcommand("reconstruct", "Reconstruct voxels from two views with a trained checkpoint's reconstructor");
  auto a = std::make_shared<ReconstructArgs>();
  cmd->add_option("--checkpoint", a->checkpoint, "A 3d-nvs or pix2vox checkpoint of nvs train")->required();
  cmd->add_option("--images", a->images, "The two views: A.png B.png")->type_name("A B")->required()->expected(1, 1 << 20);
  cmd->add_option("--views", a->views,
                  "Which of the model's views A and B are (KA KB). Checked and reported; the reconstructor takes no poses, so they do not "
                  "change the result")
      ->type_name("KA KB")
      ->required()
      ->expected(1, 1 << 20);
  cmd->add_option("--out", a->out, "Output .binvox (32^3 over the unit cube)")->required();
  cmd->add_option("--png", a->png, "Also render the voxels as cubes to this PNG");
  cmd->add_option("--threshold", a->threshold, "Occupied where the predicted probability is at least this (the evaluation's 0.3)")
      ->default_val(0.3f)
      ->check(CLI::Range(0.0f, 1.0f));
  cmd->add_option("--device", common.device, "Device: index or part of its name (default: $NVS_DEVICE, then automatic)");
  cmd->callback([a, &common] { reconstruct(*a, common.device); });
}

}  // namespace nvs::cli
