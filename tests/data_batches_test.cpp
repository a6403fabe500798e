// Training batches: the per-image preparation (composite, resize, Pix2Vox augmentation,
// normalise) as a pure function, and the threaded loader: shapes, contents, determinism
// whatever the thread count, epochs, drop_last, failures and shutdown.
#include <unistd.h>

#include <array>
#include <catch2/catch.hpp>

#include "support.hpp"
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <string>

#include "engine/error.hpp"
#include "trainer/data/augment.hpp"
#include "trainer/data/batches.hpp"
#include "trainer/data/image.hpp"
#include "trainer/data/voxels.hpp"

using namespace nvs;
using namespace nvs::data;
namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

struct TempDir : nvs::test::ScratchDir {
  TempDir() : ScratchDir("batches-test") {}
};

AugmentOptions no_augment(float background = 1.0f) {
  AugmentOptions o;
  o.enabled = false;
  o.fixed_background = background;
  return o;
}

// Only the random background (no jitter, no lighting noise).
AugmentOptions background_only() {
  AugmentOptions o;
  o.jitter = 0;
  o.pca_noise = 0;
  return o;
}

Image uniform_image(int size, uint8_t r, uint8_t g, uint8_t b, uint8_t a) {
  Image im = make_image(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      uint8_t* p = im.pixel(x, y);
      p[0] = r, p[1] = g, p[2] = b, p[3] = a;
    }
  return im;
}

// The value prepare_image must give without augmentation: rgb * alpha + bg * (1 - alpha),
// normalised, with the same float operations.
float composited(const Image& im, int x, int y, int c, const AugmentOptions& o) {
  const uint8_t* p = im.pixel(x, y);
  float a = p[3] / 255.0f;
  float v = p[c] / 255.0f * a + o.fixed_background * (1 - a);
  return (v - o.mean) / o.std;
}

// A view of object `obj`: colours that tell objects, views and pixels apart; a transparent
// stripe, a half-covered column and an opaque rest.
Image view_image(int obj, int view, int size) {
  Image im = make_image(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      uint8_t* p = im.pixel(x, y);
      p[0] = uint8_t(30 * obj + 10 * view + x);
      p[1] = uint8_t(200 - 20 * y - view);
      p[2] = uint8_t(7 * obj + 3 * x * y);
      p[3] = x < 2 ? 0 : x == 2 ? 100 : 255;
    }
  return im;
}

VoxelGrid object_voxels(int obj, int dim) {
  VoxelGrid g = VoxelGrid::empty(dim);
  for (int x = 0; x < dim; ++x)
    for (int y = 0; y < dim; ++y)
      for (int z = 0; z < dim; ++z) g.occupied[g.index(x, y, z)] = (x + 2 * y + 3 * z + obj) % 5 == 0;
  return g;
}

// `count` objects with `views` PNGs of `size` pixels and a binvox of `dim` each.
struct Fixture {
  TempDir dir;
  std::vector<ObjectEntry> entries;
  Fixture(int count, int views = 3, int size = 6, int dim = 4) {
    for (int i = 0; i < count; ++i) {
      ObjectEntry e;
      e.category = "thing";
      e.id = "obj" + std::to_string(i);
      fs::path d = dir.path / e.id;
      fs::create_directories(d);
      for (int v = 0; v < views; ++v) {
        char name[16];
        std::snprintf(name, sizeof name, "%02d.png", v);
        e.images.push_back(d / name);
        write_png(view_image(i, v, size), e.images.back());
      }
      e.views.resize(size_t(views));
      e.voxels = d / "model.binvox";
      write_binvox(object_voxels(i, dim), e.voxels);
      entries.push_back(std::move(e));
    }
  }
  std::vector<const ObjectEntry*> list() const {
    std::vector<const ObjectEntry*> l;
    for (auto& e : entries) l.push_back(&e);
    return l;
  }
  int position(const ObjectEntry* e) const { return int(e - entries.data()); }
};

std::vector<Batch> whole_epoch(BatchLoader& loader, uint64_t epoch) {
  loader.start_epoch(epoch);
  std::vector<Batch> out;
  while (auto b = loader.next()) out.push_back(std::move(*b));
  return out;
}

bool same_bytes(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void write_garbage(const fs::path& p) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << "\x89PNG\r\n\x1a\n but then nothing an image needs";
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

TEST_CASE("augment: without augmentation a view is composited onto the fixed grey and normalised", "[batches]") {
  Image im = make_image(2, 2);
  const uint8_t pixels[4][4] = {{255, 0, 0, 255}, {10, 20, 30, 0}, {200, 100, 50, 128}, {0, 255, 64, 1}};
  for (int i = 0; i < 4; ++i) std::memcpy(im.pixel(i % 2, i / 2), pixels[i], 4);
  for (float bg : {1.0f, 0.5f}) {
    AugmentOptions o = no_augment(bg);
    std::vector<float> out = prepare_image(im, 0, o, 123);
    REQUIRE(out.size() == 3 * 4);
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < 4; ++i) CHECK(out[size_t(c) * 4 + i] == composited(im, i % 2, i / 2, c, o));
    // Opaque red and the transparent pixel, by hand: red is (1, -1, -1); transparent is the grey.
    CHECK(out[0] == 1.0f);
    CHECK(out[4] == -1.0f);
    CHECK(out[1] == (bg - 0.5f) / 0.5f);
    CHECK(out[5] == (bg - 0.5f) / 0.5f);
    CHECK(prepare_image(im, 2, o, 999) == out);  // same size: no resize; no augmentation: no seed
  }
}

TEST_CASE("augment: resizing weights colour by alpha, so silhouettes get no dark halo", "[batches]") {
  // A white 2x2 square on transparent black in an 8x8 image.
  Image im = make_image(8, 8);
  for (int y = 3; y < 5; ++y)
    for (int x = 3; x < 5; ++x) std::memset(im.pixel(x, y), 255, 4);
  for (int size : {4, 12}) {  // INTER_AREA shrinking, INTER_LINEAR growing
    std::vector<float> on_white = prepare_image(im, size, no_augment(1.0f), 0);
    std::vector<float> on_black = prepare_image(im, size, no_augment(0.0f), 0);
    REQUIRE(on_white.size() == 3 * size_t(size) * size);
    float lowest = 1, partial = 0;
    for (size_t i = 0; i < on_white.size(); ++i) {
      lowest = std::min(lowest, on_white[i]);
      float coverage = on_black[i] * 0.5f + 0.5f;  // on black the value is the coverage
      if (coverage > 0.01f && coverage < 0.99f) partial = coverage;
    }
    std::printf("resize 8 -> %d: darkest composite on white %.7f (1 = no halo), a partial edge coverage %.3f\n", size, lowest, partial);
    CHECK(lowest > 1.0f - 1e-5f);
    CHECK(partial > 0);  // edges really are partially covered, so a halo would have shown
  }
  // 8 -> 4 by area: output pixel (1, 1) covers source pixels 2..3 x 2..3, one of them white.
  CHECK(prepare_image(im, 4, no_augment(0.0f), 0)[1 * 4 + 1] == Approx(0.25f * 2 - 1).margin(1e-6));
}

TEST_CASE("augment: draws are a function of the seed and stay within the options' ranges", "[batches]") {
  AugmentOptions o;
  o.jitter = 0.4f;
  std::array<float, 2> bright{2, 0}, bg{2, 0};
  std::set<std::array<int, 3>> orders;
  for (uint64_t seed = 0; seed < 1000; ++seed) {
    AugmentDraw d = draw_augment(o, seed);
    for (float f : {d.brightness, d.contrast, d.saturation}) {
      CHECK(f >= 0.6f);
      CHECK(f <= 1.4f);
    }
    for (float b : d.background) {
      CHECK(b >= o.background_lo);
      CHECK(b <= o.background_hi);
      bg = {std::min(bg[0], b), std::max(bg[1], b)};
    }
    bright = {std::min(bright[0], d.brightness), std::max(bright[1], d.brightness)};
    std::array<int, 3> sorted = d.order;
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == std::array<int, 3>{0, 1, 2});
    orders.insert(d.order);
    AugmentDraw again = draw_augment(o, seed);
    CHECK(again.background == d.background);
    CHECK(again.lighting == d.lighting);
  }
  std::printf("1000 draws: brightness in [%.4f, %.4f], background in [%.4f, %.4f], %zu jitter orders\n", bright[0], bright[1], bg[0], bg[1],
              orders.size());
  CHECK(bright[0] < 0.62f);
  CHECK(bright[1] > 1.38f);
  CHECK(bg[0] < o.background_lo + 0.01f);
  CHECK(bg[1] > o.background_hi - 0.01f);
  CHECK(orders.size() == 6);
  CHECK(draw_augment(o, 1).background != draw_augment(o, 2).background);

  AugmentDraw off = draw_augment(no_augment(0.25f), 7);
  CHECK(off.background == std::array<float, 3>{0.25f, 0.25f, 0.25f});
  CHECK((off.brightness == 1 && off.contrast == 1 && off.saturation == 1));
  CHECK(off.lighting == std::array<float, 3>{0, 0, 0});
}

TEST_CASE("augment: where alpha is 0 the view shows the random background colour", "[batches]") {
  Image im = view_image(1, 0, 6);  // columns 0 and 1 transparent
  AugmentOptions o = background_only();
  for (uint64_t seed = 0; seed < 50; ++seed) {
    AugmentDraw d = draw_augment(o, seed);
    std::vector<float> out = prepare_image(im, 0, o, seed);
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 2; ++x) CHECK(out[size_t(c) * 36 + y * 6 + x] == (d.background[size_t(c)] - o.mean) / o.std);
    // Opaque pixels keep their colour: no jitter and no lighting noise here.
    CHECK(out[5] == composited(im, 5, 0, 0, no_augment()));
  }
}

TEST_CASE("augment: brightness scales a uniform grey by a factor within the jitter bounds", "[batches]") {
  // On a uniform grey, contrast (blend with the mean grey) and saturation (blend with the
  // pixel's grey) change nothing but the 1e-4 by which torchvision's grey weights miss 1.
  Image im = uniform_image(3, 128, 128, 128, 255);
  AugmentOptions o;
  o.jitter = 0.4f;
  o.pca_noise = 0;
  float v = 128 / 255.0f, lo = 2, hi = 0;
  for (uint64_t seed = 0; seed < 300; ++seed) {
    std::vector<float> out = prepare_image(im, 0, o, seed);
    float ratio = (out[0] * o.std + o.mean) / v;
    CHECK(ratio == Approx(draw_augment(o, seed).brightness).margin(1e-3));
    CHECK(ratio >= 0.6f - 1e-3f);
    CHECK(ratio <= 1.4f + 1e-3f);
    for (float x : out) CHECK(x == out[0]);  // uniform stays uniform
    lo = std::min(lo, ratio), hi = std::max(hi, ratio);
  }
  std::printf("brightness jitter 0.4 on grey: output/input in [%.4f, %.4f]\n", lo, hi);
  CHECK(lo < 0.65f);
  CHECK(hi > 1.35f);
}

TEST_CASE("augment: PCA lighting moves a grey along the ImageNet eigenvectors with N(0, pca_noise) weights", "[batches]") {
  const double eigval[3] = {0.2175, 0.0188, 0.0045};
  const double eigvec[3][3] = {{-0.5675, 0.7192, 0.4009}, {-0.5808, -0.0045, -0.8140}, {-0.5836, -0.6948, 0.4203}};
  // M = eigvec * diag(eigval); delta = M alpha, so alpha = M^-1 delta (by cofactors).
  double m[3][3], inv[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m[r][c] = eigvec[r][c] * eigval[c];
  double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
      inv[r][c] = (m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]) / det;
    }
  Image im = uniform_image(2, 128, 128, 128, 255);
  AugmentOptions o;
  o.jitter = 0;
  o.pca_noise = 0.1f;
  const int n = 2000;
  double sum[3] = {}, sum2[3] = {}, worst = 0;
  for (int seed = 0; seed < n; ++seed) {
    std::vector<float> out = prepare_image(im, 0, o, uint64_t(seed));
    double delta[3];
    for (int c = 0; c < 3; ++c) delta[c] = double(out[size_t(c) * 4]) * o.std + o.mean - 128 / 255.0;
    AugmentDraw d = draw_augment(o, uint64_t(seed));
    for (int j = 0; j < 3; ++j) {
      double alpha = inv[j][0] * delta[0] + inv[j][1] * delta[1] + inv[j][2] * delta[2];
      worst = std::max(worst, std::fabs(alpha - d.lighting[size_t(j)]));
      sum[j] += alpha, sum2[j] += alpha * alpha;
    }
  }
  std::printf("PCA noise 0.1, %d images: recovered alphas match the draws to %.2e;", n, worst);
  CHECK(worst < 2e-3);
  for (int j = 0; j < 3; ++j) {
    double mean = sum[j] / n, sd = std::sqrt(sum2[j] / n - mean * mean);
    std::printf(" alpha%d mean %+.4f sd %.4f;", j, mean, sd);
    CHECK(std::fabs(mean) < 0.01);
    CHECK(sd == Approx(0.1).epsilon(0.08));
  }
  std::printf("\n");
}

TEST_CASE("augment: full augmentation stays in the normalised range and changes the view", "[batches]") {
  Image im = view_image(3, 1, 8);
  AugmentOptions o;  // the defaults: jitter 0.4, PCA noise 0.1
  std::vector<float> plain = prepare_image(im, 6, no_augment(), 0);
  std::vector<float> previous;
  double smallest_change = 1e9;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    std::vector<float> out = prepare_image(im, 6, o, seed);
    REQUIRE(out.size() == plain.size());
    double change = 0;
    for (size_t i = 0; i < out.size(); ++i) {
      CHECK(out[i] >= -1.0f);
      CHECK(out[i] <= 1.0f);
      change += std::fabs(out[i] - plain[i]);
    }
    smallest_change = std::min(smallest_change, change / double(out.size()));
    CHECK(out != previous);
    CHECK(prepare_image(im, 6, o, seed) == out);
    previous = std::move(out);
  }
  std::printf("full augmentation, 100 seeds: smallest mean |augmented - plain| %.4f\n", smallest_change);
  CHECK(smallest_change > 0.005);
}

TEST_CASE("augment: bad options and images are refused", "[batches]") {
  Image im = uniform_image(2, 1, 2, 3, 255);
  AugmentOptions o;
  o.std = 0;
  CHECK_THROWS_AS(prepare_image(im, 0, o, 0), Error);
  o = AugmentOptions{};
  o.background_lo = 0.9f, o.background_hi = 0.1f;
  CHECK_THROWS_WITH(prepare_image(im, 0, o, 0), Contains("background range"));
  Image broken = im;
  broken.rgba.resize(3);
  CHECK_THROWS_AS(prepare_image(broken, 0, AugmentOptions{}, 0), Error);
  CHECK_THROWS_AS(prepare_image(im, -1, AugmentOptions{}, 0), Error);
}

TEST_CASE("batches: shapes and contents without augmentation", "[batches]") {
  Fixture f(5);
  BatchOptions o;
  o.batch = 2;
  o.shuffle = false;
  o.drop_last = false;
  o.threads = 2;
  o.augment = no_augment();
  BatchLoader loader(f.list(), o);
  CHECK(loader.batches_per_epoch() == 3);
  std::vector<Batch> batches = whole_epoch(loader, 4);
  REQUIRE(batches.size() == 3);
  CHECK(!loader.next());  // stays at the end
  int position = 0;
  for (size_t bi = 0; bi < batches.size(); ++bi) {
    const Batch& b = batches[bi];
    CHECK(b.epoch == 4);
    CHECK(b.index == bi);
    CHECK(b.size == (bi < 2 ? 2 : 1));
    CHECK(b.views == 3);
    CHECK(b.image_size == 6);
    CHECK(b.voxel_dim == 4);
    REQUIRE(b.images.size() == size_t(b.size) * 3 * 3 * 36);
    REQUIRE(b.voxels.size() == size_t(b.size) * 64);
    REQUIRE(b.objects.size() == size_t(b.size));
    for (int k = 0; k < b.size; ++k, ++position) {
      CHECK(f.position(b.objects[size_t(k)]) == position);  // no shuffle: list order
      for (int v = 0; v < 3; ++v) {
        Image im = view_image(position, v, 6);
        const float* plane = b.images.data() + ((size_t(k) * 3 + v) * 3) * 36;
        int wrong = 0;
        for (int c = 0; c < 3; ++c)
          for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 6; ++x) wrong += plane[c * 36 + y * 6 + x] != composited(im, x, y, c, o.augment);
        CHECK(wrong == 0);
      }
      VoxelGrid g = object_voxels(position, 4);
      std::vector<float> want(g.occupied.begin(), g.occupied.end());
      CHECK(std::vector<float>(b.voxels.begin() + k * 64, b.voxels.begin() + (k + 1) * 64) == want);
    }
  }
  CHECK(position == 5);

  o.image_size = 3;
  BatchLoader small(f.list(), o);
  small.start_epoch(0);
  auto b = small.next();
  REQUIRE(b);
  CHECK(b->image_size == 3);
  CHECK(b->images.size() == 2 * 3 * 3 * 9u);
  for (float x : b->images) {
    CHECK(x >= -1.0f);
    CHECK(x <= 1.0f);
  }
}

TEST_CASE("batches: the same seed gives the same bytes whatever the number of threads", "[batches]") {
  Fixture f(7);
  BatchOptions o;
  o.batch = 3;
  o.drop_last = false;
  o.image_size = 4;  // resized, augmented, shuffled
  o.seed = 11;
  o.threads = 1;
  o.prefetch = 1;
  BatchLoader one(f.list(), o);
  o.threads = 3;
  o.prefetch = 3;
  BatchLoader three(f.list(), o);
  o.seed = 12;
  BatchLoader other_seed(f.list(), o);
  size_t bytes = 0;
  bool seed_matters = false;
  for (uint64_t epoch : {0, 1}) {
    std::vector<Batch> a = whole_epoch(one, epoch), b = whole_epoch(three, epoch), c = whole_epoch(other_seed, epoch);
    REQUIRE(a.size() == 3);
    REQUIRE(b.size() == a.size());
    for (size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i].objects == b[i].objects);
      CHECK(same_bytes(a[i].images, b[i].images));
      CHECK(same_bytes(a[i].voxels, b[i].voxels));
      bytes += a[i].images.size() * sizeof(float);
      seed_matters = seed_matters || !same_bytes(a[i].images, c[i].images);
    }
  }
  std::printf("threads 1 vs 3: %zu image bytes identical over 2 epochs\n", bytes);
  CHECK(seed_matters);
}

TEST_CASE("batches: every object once per epoch, in an order that changes with the epoch", "[batches]") {
  Fixture f(8, 1, 4, 2);
  BatchOptions o;
  o.batch = 3;
  o.drop_last = false;
  o.seed = 5;
  o.threads = 2;
  BatchLoader loader(f.list(), o);
  std::vector<std::vector<int>> orders;
  for (uint64_t epoch = 0; epoch < 4; ++epoch) {
    std::vector<int> order;
    for (const Batch& b : whole_epoch(loader, epoch))
      for (const ObjectEntry* e : b.objects) order.push_back(f.position(e));
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7});
    std::printf("epoch %llu order:", static_cast<unsigned long long>(epoch));
    for (int i : order) std::printf(" %d", i);
    std::printf("\n");
    orders.push_back(order);
  }
  CHECK(orders[0] != orders[1]);
  CHECK(orders[1] != orders[2]);
  CHECK(orders[0] != std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7});
  // The order is a function of (seed, epoch): epoch 1 again gives epoch 1's order.
  std::vector<int> again;
  for (const Batch& b : whole_epoch(loader, 1))
    for (const ObjectEntry* e : b.objects) again.push_back(f.position(e));
  CHECK(again == orders[1]);
}

TEST_CASE("batches: drop_last drops the final partial batch", "[batches]") {
  Fixture f(5, 1, 4, 2);
  BatchOptions o;
  o.batch = 2;
  for (bool drop : {true, false}) {
    o.drop_last = drop;
    BatchLoader loader(f.list(), o);
    std::vector<Batch> batches = whole_epoch(loader, 0);
    size_t objects = 0;
    for (auto& b : batches) objects += size_t(b.size);
    std::printf("5 objects, batch 2, drop_last %d: %zu batches, %zu objects\n", int(drop), batches.size(), objects);
    CHECK(batches.size() == loader.batches_per_epoch());
    CHECK(batches.size() == (drop ? 2u : 3u));
    CHECK(objects == (drop ? 4u : 5u));
    CHECK(batches.back().size == (drop ? 2 : 1));
  }
  o.drop_last = true;
  o.batch = 6;
  CHECK_THROWS_WITH(BatchLoader(f.list(), o), Contains("fewer than one batch"));
  CHECK_THROWS_WITH(BatchLoader({}, o), Contains("no objects"));
  o.batch = 2;
  BatchLoader loader(f.list(), o);
  CHECK_THROWS_AS(loader.next(), Error);  // before start_epoch
}

TEST_CASE("batches: a corrupt PNG or binvox is rethrown from next() naming the file", "[batches]") {
  Fixture f(6);
  write_garbage(f.entries[2].images[1]);
  write_garbage(f.entries[5].voxels);
  BatchOptions o;
  o.batch = 2;
  o.shuffle = false;
  o.threads = 3;
  auto t0 = std::chrono::steady_clock::now();
  {
    BatchLoader loader(f.list(), o);
    loader.start_epoch(0);
    CHECK(loader.next());
    CHECK_THROWS_WITH(loader.next(), Contains(f.entries[2].images[1].string()));
    CHECK_THROWS_WITH(loader.next(), Contains(f.entries[5].voxels.string()));
    CHECK(!loader.next());
    // Failing again, then dropped without reading on.
    loader.start_epoch(1);
  }
  double s = seconds_since(t0);
  std::printf("corrupt files: errors rethrown, loader gone after %.3f s\n", s);
  CHECK(s < 5);
}

TEST_CASE("batches: objects that disagree in sizes are refused naming the object", "[batches]") {
  Fixture f(3);
  BatchOptions o;
  o.batch = 3;
  o.shuffle = false;
  SECTION("a view of another size") {
    write_png(view_image(1, 2, 5), f.entries[1].images[2]);
    BatchLoader loader(f.list(), o);
    loader.start_epoch(0);
    CHECK_THROWS_WITH(loader.next(), Contains("thing/obj1") && Contains("view 2"));
  }
  SECTION("voxel grids of another size") {
    write_binvox(object_voxels(2, 8), f.entries[2].voxels);
    BatchLoader loader(f.list(), o);
    loader.start_epoch(0);
    CHECK_THROWS_WITH(loader.next(), Contains("thing/obj2") && Contains("voxel grid"));
  }
  SECTION("a different number of views") {
    f.entries[0].images.pop_back();
    CHECK_THROWS_WITH(BatchLoader(f.list(), o), Contains("thing/obj0"));
  }
}

TEST_CASE("batches: restarting or dropping a loader mid-epoch neither hangs nor mixes epochs", "[batches]") {
  Fixture f(12, 2, 48);  // large enough that work is in flight when the loader restarts or goes
  BatchOptions o;
  o.batch = 2;
  o.image_size = 40;
  o.seed = 3;
  o.threads = 3;
  o.prefetch = 3;
  BatchLoader fresh(f.list(), o);
  std::vector<Batch> want = whole_epoch(fresh, 1);

  BatchLoader loader(f.list(), o);
  loader.start_epoch(0);
  REQUIRE(loader.next());
  std::vector<Batch> got = whole_epoch(loader, 1);  // epoch 0's batches in flight are dropped
  REQUIRE(got.size() == want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    CHECK(got[i].epoch == 1);
    CHECK(got[i].objects == want[i].objects);
    CHECK(same_bytes(got[i].images, want[i].images));
  }

  auto t0 = std::chrono::steady_clock::now();
  {
    BatchLoader dropped(f.list(), o);
    dropped.start_epoch(0);
    REQUIRE(dropped.next());
  }
  {
    BatchLoader never_read(f.list(), o);
    never_read.start_epoch(0);
  }
  double s = seconds_since(t0);
  std::printf("two loaders dropped mid-epoch in %.3f s\n", s);
  CHECK(s < 5);
}
