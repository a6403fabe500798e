#include "augment.hpp"

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/error.hpp"
#include "seeded_random.hpp"

namespace nvs::data {

namespace {

// AlexNet's PCA of ImageNet RGB (as in fb.resnet.torch and Pix2Vox): eigenvalues, and the
// eigenvectors as the columns of kEigvec (row = output channel).
constexpr float kEigval[3] = {0.2175f, 0.0188f, 0.0045f};
constexpr float kEigvec[3][3] = {{-0.5675f, 0.7192f, 0.4009f}, {-0.5808f, -0.0045f, -0.8140f}, {-0.5836f, -0.6948f, 0.4203f}};
// torchvision's rgb_to_grayscale weights, which its ColorJitter uses for contrast and saturation.
constexpr float kGrey[3] = {0.2989f, 0.587f, 0.114f};

// Planar rgb working image: channel c of pixel i at c * n + i.
struct Planes {
  float* data;
  size_t n;
  float* channel(int c) const { return data + size_t(c) * n; }
  float grey(size_t i) const { return kGrey[0] * data[i] + kGrey[1] * data[n + i] + kGrey[2] * data[2 * n + i]; }
};

float clamp01(float x) { return std::min(1.0f, std::max(0.0f, x)); }

void brightness(const Planes& p, float f) {
  for (int c = 0; c < 3; ++c)
    for (size_t i = 0; i < p.n; ++i) p.channel(c)[i] = clamp01(p.channel(c)[i] * f);
}

// Blend with the image's mean grey (one value for the whole image).
void contrast(const Planes& p, float f) {
  double sum = 0;
  for (size_t i = 0; i < p.n; ++i) sum += p.grey(i);
  float mean = float(sum / double(p.n));
  for (int c = 0; c < 3; ++c)
    for (size_t i = 0; i < p.n; ++i) p.channel(c)[i] = clamp01(f * p.channel(c)[i] + (1 - f) * mean);
}

// Blend each pixel with its own grey.
void saturation(const Planes& p, float f) {
  for (size_t i = 0; i < p.n; ++i) {
    float g = p.grey(i);
    for (int c = 0; c < 3; ++c) p.channel(c)[i] = clamp01(f * p.channel(c)[i] + (1 - f) * g);
  }
}

// rgb += eigvec * (alpha * eigval), clamped so the normalised input keeps the range of images.
void lighting(const Planes& p, const std::array<float, 3>& alpha) {
  for (int c = 0; c < 3; ++c) {
    float delta = 0;
    for (int j = 0; j < 3; ++j) delta += kEigvec[c][j] * alpha[size_t(j)] * kEigval[j];
    for (size_t i = 0; i < p.n; ++i) p.channel(c)[i] = clamp01(p.channel(c)[i] + delta);
  }
}

// RGBA8 -> float RGBA premultiplied by alpha, resized there so that transparent pixels (whose
// colour is meaningless) carry no weight: no dark halo along the silhouette.
cv::Mat premultiplied(const Image& image, int width, int height) {
  cv::Mat m(image.height, image.width, CV_32FC4);
  for (int y = 0; y < image.height; ++y) {
    auto* row = m.ptr<cv::Vec4f>(y);
    for (int x = 0; x < image.width; ++x) {
      const uint8_t* px = image.pixel(x, y);
      float a = px[3] / 255.0f;
      row[x] = cv::Vec4f(px[0] / 255.0f * a, px[1] / 255.0f * a, px[2] / 255.0f * a, a);
    }
  }
  if (width == image.width && height == image.height) return m;
  bool shrinking = width <= image.width && height <= image.height;
  cv::Mat resized;
  cv::resize(m, resized, cv::Size(width, height), 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
  return resized;
}

}  // namespace

void check_augment_options(const AugmentOptions& o) {
  auto bad = [](const std::string& what) { throw Error("augmentation options: " + what); };
  if (!(o.std > 0)) bad("std must be positive, not " + std::to_string(o.std));
  if (!(o.background_lo <= o.background_hi)) bad("background range [" + std::to_string(o.background_lo) + ", " + std::to_string(o.background_hi) + "] is empty");
  if (!(o.jitter >= 0)) bad("jitter must be at least 0, not " + std::to_string(o.jitter));
  if (!(o.pca_noise >= 0)) bad("pca_noise must be at least 0, not " + std::to_string(o.pca_noise));
}

// Always the same draws in the same order when enabled, so changing one strength does not
// shift the random numbers of the others.
AugmentDraw draw_augment(const AugmentOptions& o, uint64_t seed) {
  AugmentDraw d;
  if (!o.enabled) {
    d.background.fill(o.fixed_background);
    return d;
  }
  SeededRandom rng(seed);
  for (float& b : d.background) b = float(rng.uniform(o.background_lo, o.background_hi));
  double lo = std::max(0.0, 1.0 - double(o.jitter)), hi = 1.0 + double(o.jitter);
  d.brightness = float(rng.uniform(lo, hi));
  d.contrast = float(rng.uniform(lo, hi));
  d.saturation = float(rng.uniform(lo, hi));
  for (size_t i = 2; i > 0; --i) std::swap(d.order[i], d.order[rng.below(i + 1)]);
  for (float& a : d.lighting) a = float(rng.normal() * o.pca_noise);
  return d;
}

void prepare_image_into(const Image& image, int size, const AugmentOptions& o, uint64_t seed, float* out) {
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != size_t(image.width) * image.height * 4)
    throw Error("prepare_image: an image of " + std::to_string(image.width) + "x" + std::to_string(image.height) + " with " +
                std::to_string(image.rgba.size()) + " bytes");
  if (size < 0) throw Error("prepare_image: size " + std::to_string(size) + " (0 keeps the image's size)");
  check_augment_options(o);
  int width = size > 0 ? size : image.width, height = size > 0 ? size : image.height;
  cv::Mat src = premultiplied(image, width, height);
  AugmentDraw d = draw_augment(o, seed);

  Planes p{out, size_t(width) * height};
  for (int y = 0; y < height; ++y) {
    const auto* row = src.ptr<cv::Vec4f>(y);
    for (int x = 0; x < width; ++x) {
      size_t i = size_t(y) * width + x;
      float a = row[x][3];
      for (int c = 0; c < 3; ++c) p.channel(c)[i] = row[x][c] + d.background[size_t(c)] * (1 - a);
    }
  }
  if (o.enabled) {
    for (int step : d.order) {
      if (step == 0) brightness(p, d.brightness);
      if (step == 1) contrast(p, d.contrast);
      if (step == 2) saturation(p, d.saturation);
    }
    lighting(p, d.lighting);
  }
  for (size_t i = 0; i < 3 * p.n; ++i) out[i] = (out[i] - o.mean) / o.std;
}

std::vector<float> prepare_image(const Image& image, int size, const AugmentOptions& o, uint64_t seed) {
  int width = size > 0 ? size : image.width, height = size > 0 ? size : image.height;
  std::vector<float> out(3 * size_t(std::max(width, 0)) * size_t(std::max(height, 0)));
  prepare_image_into(image, size, o, seed, out.data());
  return out;
}

}  // namespace nvs::data
