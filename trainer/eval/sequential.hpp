#pragma once
// Sequential next-view selection (`nvs eval --views N`; the paper's stated future work): from a
// base view, N - 1 next views taken one at a time, each reconstruction fusing every view taken
// so far (model::ViewSetFusion). At each step one forward pass of the model, given the views
// seen, reconstructs the object with each candidate added and gives NVS-Net's p (from the
// seen views' mean trunk features; NvsModel). Each selector then takes a view not seen yet:
//   3d-nvs    the most probable by p;
//   farthest  the view whose nearest seen view is farthest on the sphere (greedy farthest
//             point; for one seen view, the pair protocol's farthest);
//   oracle    the best by ground-truth IoU (greedy: a bound on what choosing one view at a
//             time can gain, not on every set of N views);
//   random    uniform, in seeded draws; its IoU at each step is the mean over the unseen
//             candidates, the exact expectation of that step given the draws before it.
// The curve is the IoU at n views for n = 1 (the base alone) .. N. Host code only; the device
// loop is evaluate.hpp's record_sequences.
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "trainer/data/seeded_random.hpp"
#include "trainer/data/views.hpp"

namespace nvs::eval {

inline constexpr std::array<std::string_view, 4> kSequenceMethods = {"3d-nvs", "random", "farthest", "oracle"};

// The view `method` takes after `seen`, from the candidates' p and IoU (V each, at the
// threshold evaluated); `draw` for random only. Ties go to the lower index.
int next_view(std::string_view method, std::span<const int> seen, std::span<const float> p, std::span<const double> iou,
              std::span<const data::View> views, data::SeededRandom& draw);
// The IoU `method` is scored with at this step: the chosen view's, or random's mean over the
// unseen candidates.
double step_iou(std::string_view method, std::span<const int> seen, int chosen, std::span<const double> iou);

// One object: per method of kSequenceMethods, the IoU at 1 .. N views, the mean over its base
// views (and random's draws).
struct SequenceRecord {
  std::string category, id;
  std::array<std::vector<double>, kSequenceMethods.size()> iou;
};

// {"views": [1 .. N], "objects", "threshold", "draws", "methods": {METHOD: {"iou": [N],
// "ci95": [[lo, hi] x N]}}, "paired_differences": {"3d-nvs - random" and "3d-nvs - farthest":
// {"mean": [N], "ci95": [N]}}}: means over objects with 95% bootstrap intervals resampled
// within categories, as summarize() does for pairs.
nlohmann::ordered_json summarize_sequences(const std::vector<SequenceRecord>& records, double threshold, int draws, int resamples = 1000,
                                           uint64_t seed = 0);

}  // namespace nvs::eval
