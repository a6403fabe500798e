#pragma once
// One view as the network reads it: resized, composited onto a background, augmented as
// Pix2Vox's training transforms do (DESIGN.md section 6) and normalised, [3][size][size] floats.
// A pure function of (image, size, options, seed), so batches do not depend on which thread
// made them, and the evaluation and `nvs select` prepare a single image the same way (with
// options.enabled false).
#include <array>
#include <cstdint>
#include <vector>

#include "batches.hpp"
#include "image.hpp"

namespace nvs::data {

// The random choices for one image. With augmentation off: the fixed background, factors 1,
// no lighting noise.
struct AugmentDraw {
  std::array<float, 3> background{};                 // rgb in [background_lo, background_hi]
  float brightness = 1, contrast = 1, saturation = 1;  // each in [max(0, 1 - jitter), 1 + jitter]
  std::array<int, 3> order{0, 1, 2};                 // 0 brightness, 1 contrast, 2 saturation
  std::array<float, 3> lighting{};                   // AlexNet PCA alphas, N(0, pca_noise)
};

// Throws nvs::Error for options that cannot be applied (std 0, lo > hi, negative strengths).
void check_augment_options(const AugmentOptions& options);

AugmentDraw draw_augment(const AugmentOptions& options, uint64_t seed);

// `size` 0 keeps the image's width and height; out holds 3 * height * width floats, CHW.
void prepare_image_into(const Image& image, int size, const AugmentOptions& options, uint64_t seed, float* out);
std::vector<float> prepare_image(const Image& image, int size, const AugmentOptions& options, uint64_t seed);

}  // namespace nvs::data
