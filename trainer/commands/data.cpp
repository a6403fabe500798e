// `nvs data make`, `nvs data check`, `nvs render`, `nvs voxelize`: datasets and a user's own
// meshes, rendered and voxelized on the device.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "engine/context.hpp"
#include "engine/error.hpp"
#include "progress.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/image_text.hpp"
#include "trainer/data/mesh_io.hpp"
#include "trainer/data/shape_random.hpp"
#include "trainer/data/shapes.hpp"
#include "trainer/data/store_format.hpp"
#include "trainer/data/store_writer.hpp"
#include "trainer/data/image.hpp"
#include "trainer/data/voxel_files.hpp"
#include "trainer/data/voxels.hpp"

namespace nvs::cli {

namespace fs = std::filesystem;
using namespace nvs::data;

namespace {

// A procedural object's id: 16 hex digits of its shape stream's seed, like ShapeNet's hashed
// ids; the same request names the same objects on every run.
std::string procedural_id(std::string_view category, uint64_t index, uint64_t seed) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(mix64(shape_stream(category, index, seed))));
  return b;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// One object to make: where its mesh comes from.
struct Job {
  StoreObject object;
  uint64_t index = 0;  // procedural
  fs::path mesh;       // from a file (ShapeNetCore)
};

// ShapeNetCore v1 (<synset>/<id>/model.obj) or v2 (<synset>/<id>/models/model_normalized.obj).
std::vector<Job> shapenet_jobs(const fs::path& root, const std::vector<std::string>& categories) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw Error(root.string() + ": no such ShapeNetCore directory");
  // Entries that cannot be listed or stat'ed are skipped here; an object whose files cannot be
  // read fails on its own, listed at the end.
  auto subdirectories = [&](const fs::path& dir) {
    std::vector<fs::path> out;
    std::error_code e;
    for (fs::directory_iterator it(dir, e), end; !e && it != end; it.increment(e))
      if (it->is_directory(e)) out.push_back(it->path());
    std::sort(out.begin(), out.end());
    return out;
  };
  std::vector<Job> jobs;
  for (const fs::path& s : subdirectories(root)) {
    auto category = category_for_synset(s.filename().string());
    if (!category) continue;
    if (!categories.empty() && std::find(categories.begin(), categories.end(), *category) == categories.end()) continue;
    for (const fs::path& d : subdirectories(s)) {
      Job j;
      j.object = {std::string(*category), d.filename().string(), split_for(*category, d.filename().string())};
      j.mesh = fs::exists(d / "model.obj", ec) ? d / "model.obj" : d / "models" / "model_normalized.obj";
      jobs.push_back(std::move(j));
    }
  }
  if (jobs.empty()) throw Error(root.string() + ": no ShapeNetCore objects of the 13 categories found (<synset>/<id>/model.obj or models/model_normalized.obj)");
  return jobs;
}

struct MakeArgs {
  std::string out, categories, shapenet;
  int per_category = 20, views = 11, size = 128, res = 32;
  uint64_t seed = 0;
};

void data_make(const MakeArgs& a, const std::string& device) {
  std::vector<std::string> categories = split_list(a.categories);
  for (const std::string& c : categories)
    if (!is_category(c)) throw Error("--categories: unknown category '" + c + "' (known: " + category_list() + ")");
  std::vector<Job> jobs;
  if (!a.shapenet.empty()) {
    jobs = shapenet_jobs(a.shapenet, categories);
  } else {
    if (categories.empty())
      for (auto k : data::categories()) categories.emplace_back(k);
    for (const std::string& c : categories)
      for (int i = 0; i < a.per_category; ++i) {
        Job j;
        j.index = uint64_t(i);
        j.object.category = c;
        j.object.id = procedural_id(c, j.index, a.seed);
        j.object.split = split_for(c, j.object.id);
        jobs.push_back(std::move(j));
      }
  }

  ContextOptions opts;
  opts.device = device;
  Context ctx(opts);
  RenderOptions render;
  render.size = a.size;
  Renderer renderer(ctx, render);
  StoreWriter store(a.out, a.views, render, a.res);

  auto t0 = std::chrono::steady_clock::now();
  double render_s = 0;
  size_t made = 0, skipped = 0;
  std::vector<std::string> failures;
  std::vector<StoreObject> done;
  Progress progress("data make", jobs.size());
  for (size_t k = 0; k < jobs.size(); ++k) {
    const Job& j = jobs[k];
    try {
      if (store.complete(j.object)) {
        ++skipped;
      } else {
        Mesh mesh;
        if (j.mesh.empty()) {
          mesh = make_shape(j.object.category, j.index, a.seed);
        } else {
          mesh = read_mesh(j.mesh);
          normalize_to_unit_cube(mesh);
        }
        render_s += store.write(j.object, mesh, renderer);
        ++made;
      }
      done.push_back(j.object);
    } catch (const std::exception& e) {
      failures.push_back(j.object.category + "/" + j.object.id + ": " + e.what());
    }
    char fig[64];
    std::snprintf(fig, sizeof fig, "%.0f views/s", render_s > 0 ? double(made * size_t(a.views)) / render_s : 0.0);
    progress.update(k + 1, fig);
  }
  progress.finish();
  store.write_index(done, a.seed);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const size_t views = made * size_t(a.views);
  std::printf("data make: %zu objects in %s (%zu made, %zu already complete, %zu failed), %zu views rendered in %.1f s: %.0f views/s overall, "
              "%.0f views/s rendering (%d px, %d samples, %s)\n",
              done.size(), a.out.c_str(), made, skipped, failures.size(), views, secs, secs > 0 ? double(views) / secs : 0.0,
              render_s > 0 ? double(views) / render_s : 0.0, a.size, renderer.samples(), ctx.profile().name.c_str());
  if (!failures.empty()) {
    std::fprintf(stderr, "data make: %zu object(s) failed:\n", failures.size());
    for (const std::string& f : failures) std::fprintf(stderr, "  %s\n", f.c_str());
    throw Error(std::to_string(failures.size()) + " of " + std::to_string(jobs.size()) + " objects failed (listed above); the others are in " +
                (fs::path(a.out) / store::kIndexFile).string());
  }
}

// A contact sheet of the procedural shapes: a row per category, for each instance its view at
// elevation 30 and, beside it, its voxel grid rendered from the same view.
void data_sheet(const std::string& out, int per_category, uint64_t seed, int size, const std::string& device) {
  ContextOptions opts;
  opts.device = device;
  Context ctx(opts);
  RenderOptions ro;
  ro.size = size;
  Renderer renderer(ctx, ro);
  const View view = view_set(11)[3];  // azimuth 0, elevation 30
  const int label = 110, cols = 2 * per_category;
  auto cats = data::categories();
  Image sheet = make_image(label + cols * size, int(cats.size()) * size);
  for (auto& b : sheet.rgba) b = 255;
  auto paste = [&](const Image& im, int x0, int y0) {
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const uint8_t* p = im.pixel(x, y);
        uint8_t* q = sheet.pixel(x0 + x, y0 + y);
        for (int c = 0; c < 3; ++c) q[c] = uint8_t((p[c] * p[3] + q[c] * (255 - p[3]) + 127) / 255);
      }
  };
  for (size_t r = 0; r < cats.size(); ++r) {
    draw_text(sheet, std::string(cats[r]), 6, int(r) * size + size / 2);
    for (int i = 0; i < per_category; ++i) {
      Mesh m = make_shape(cats[r], uint64_t(i), seed);
      paste(renderer.render(m, {&view, 1})[0], label + 2 * i * size, int(r) * size);
      paste(renderer.render(voxel_mesh(voxelize(m, 32)), {&view, 1})[0], label + (2 * i + 1) * size, int(r) * size);
    }
  }
  write_png(sheet, out);
  std::printf("data sheet: %zu categories x %d instances (mesh, voxels) -> %s\n", cats.size(), per_category, out.c_str());
}

// Opens a dataset of any layout and reads every file it lists (voxels, views, masks): the first
// one that does not read is the error. What a user runs on a copied or half-made dataset, and
// what the crash tests run on a store whose `data make` was killed.
void data_check(const std::string& dir) {
  auto t0 = std::chrono::steady_clock::now();
  Dataset d = Dataset::open(dir);
  size_t images = 0, counts[3] = {0, 0, 0};
  int voxel_dim = 0;
  for (const ObjectEntry& o : d.objects()) {
    VoxelGrid g = read_voxels(o.voxels);
    if (voxel_dim && g.dim != voxel_dim)
      throw Error(o.voxels.string() + ": " + std::to_string(g.dim) + "^3 voxels, the dataset's others are " + std::to_string(voxel_dim) + "^3");
    voxel_dim = g.dim;
    for (const fs::path& image : o.images) {
      Image im = read_image(image);
      if (d.image_size() && (im.width != d.image_size() || im.height != d.image_size()))
        throw Error(image.string() + ": " + std::to_string(im.width) + "x" + std::to_string(im.height) + ", the dataset's images are " +
                    std::to_string(d.image_size()) + " px");
      ++images;
    }
    if (o.mask) read_image(*o.mask);
    ++counts[int(o.split)];
  }
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("data check: %s (%s): %zu objects (train %zu, val %zu, test %zu), %zu images, %d^3 voxels: every file reads (%.1f s)\n", dir.c_str(),
              d.layout().c_str(), d.objects().size(), counts[int(Split::Train)], counts[int(Split::Val)], counts[int(Split::Test)], images, voxel_dim, s);
}

}  // namespace

void add_data(CLI::App& app, Common& common) {
  auto* data = app.add_subcommand("data", "Make datasets");
  data->require_subcommand(1);
  auto* make = data->add_subcommand("make", "Generate (or import from ShapeNetCore) a dataset: meshes, voxels and rendered views");
  auto a = std::make_shared<MakeArgs>();
  make->add_option("--out", a->out, "Dataset directory (made if missing; objects already complete there are kept)")->required();
  make->add_option("--categories", a->categories, "Comma-separated categories (default: all 13)");
  make->add_option("--per-category", a->per_category, "Procedural objects per category")->check(CLI::Range(1, 100000));
  make->add_option("--views", a->views, "Views per object: 11 (the model's set) or 24 (the whole sphere)")->check(CLI::IsMember({11, 24}));
  make->add_option("--size", a->size, "Image size in pixels")->check(CLI::Range(8, 1024));
  make->add_option("--res", a->res, "Voxel resolution")->check(CLI::Range(4, 256));
  make->add_option("--seed", a->seed, "Seed of the procedural shapes");
  make->add_option("--shapenet", a->shapenet, "Import this ShapeNetCore v1/v2 directory instead of generating shapes");
  make->add_option("--device", common.device, "Device: index or part of its name (default: $NVS_DEVICE, then automatic)");
  make->callback([a, &common] { data_make(*a, common.device); });

  auto* check = data->add_subcommand("check", "Read every file of a dataset (our store, R2N2, Pix3D): an error names the first that does not read");
  auto check_dir = std::make_shared<std::string>();
  check->add_option("DIR", *check_dir, "Dataset directory (or a Pix3D .json file)")->required();
  check->callback([=] { data_check(*check_dir); });

  auto* sheet = data->add_subcommand("sheet", "Render a contact sheet (PNG) of the procedural shapes and their voxels");
  auto sheet_out = std::make_shared<std::string>();
  auto sheet_n = std::make_shared<int>(4), sheet_size = std::make_shared<int>(96);
  auto sheet_seed = std::make_shared<uint64_t>(0);
  sheet->add_option("--out", *sheet_out, "PNG file")->required();
  sheet->add_option("--per-category", *sheet_n, "Instances per category")->check(CLI::Range(1, 16));
  sheet->add_option("--size", *sheet_size, "Tile size in pixels")->check(CLI::Range(32, 512));
  sheet->add_option("--seed", *sheet_seed, "Seed of the procedural shapes");
  sheet->add_option("--device", common.device, "Device: index or part of its name");
  sheet->callback([=, &common] { data_sheet(*sheet_out, *sheet_n, *sheet_seed, *sheet_size, common.device); });

  auto* render = app.add_subcommand("render", "Render a mesh file (OBJ, OFF, STL) from the view sphere");
  auto mesh = std::make_shared<std::string>(), out = std::make_shared<std::string>();
  auto views = std::make_shared<int>(11), size = std::make_shared<int>(128);
  render->add_option("MESH", *mesh, "Mesh file")->required();
  render->add_option("--out", *out, "Directory for NN.png and views.json")->required();
  render->add_option("--views", *views, "11 or 24")->check(CLI::IsMember({11, 24}));
  render->add_option("--size", *size, "Image size in pixels")->check(CLI::Range(8, 1024));
  render->add_option("--device", common.device, "Device: index or part of its name");
  render->callback([=, &common] {
    Mesh m = read_mesh(*mesh);
    normalize_to_unit_cube(m);
    ContextOptions opts;
    opts.device = common.device;
    Context ctx(opts);
    RenderOptions ro;
    ro.size = *size;
    Renderer renderer(ctx, ro);
    std::error_code ec;
    fs::create_directories(*out, ec);
    if (ec) throw Error(*out + ": cannot create (" + ec.message() + ")");
    auto set = view_set(*views);
    auto t0 = std::chrono::steady_clock::now();
    auto images = renderer.render(m, set, *mesh);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    write_views(*out, images, set, ro.camera);
    std::printf("render: %zu views of %s (%zu triangles) at %d px in %.1f ms -> %s\n", images.size(), mesh->c_str(), m.triangles(), *size, ms,
                out->c_str());
  });

  auto* vox = app.add_subcommand("voxelize", "Voxelize a mesh file (OBJ, OFF, STL) into a solid binvox grid");
  auto vmesh = std::make_shared<std::string>(), vout = std::make_shared<std::string>();
  auto res = std::make_shared<int>(32);
  auto surface = std::make_shared<bool>(false);
  vox->add_option("MESH", *vmesh, "Mesh file")->required();
  vox->add_flag("--surface", *surface, "Also mark the cells the surface passes through, as binvox does (parts thinner than a cell stay)");
  vox->add_option("--out", *vout, "Output .binvox file")->required();
  vox->add_option("--res", *res, "Resolution")->check(CLI::Range(4, 256));
  vox->callback([=] {
    Mesh m = read_mesh(*vmesh);
    const Box box = bounds(m);
    normalize_to_unit_cube(m);
    auto t0 = std::chrono::steady_clock::now();
    VoxelGrid g = voxelize(m, *res, *surface ? Fill::InteriorAndSurface : Fill::Interior);
    // The file maps the grid back onto the mesh's own coordinates, as binvox's files do: the
    // cube of the longest side, centred on the bounding box.
    const glm::vec3 extent = box.hi - box.lo;
    g.scale = std::max({extent.x, extent.y, extent.z});
    g.translate = 0.5f * (box.lo + box.hi) - 0.5f * g.scale;
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    write_binvox(g, *vout);
    std::printf("voxelize: %s (%zu triangles) -> %s: %d^3, %zu occupied (%.1f%%), %.1f ms\n", vmesh->c_str(), m.triangles(), vout->c_str(), *res,
                g.count(), 100.0 * double(g.count()) / double(g.occupied.size()), ms);
  });
}

}  // namespace nvs::cli
