#pragma once
// The numbers of `nvs eval` (DESIGN.md section 7) from what the model produced: for every
// (object, base view) the IoU of each of the V two-view reconstructions (base, i) at the
// protocol's thresholds and NVS-Net's p, and from those every selector's IoU, per category and
// overall with 95% bootstrap intervals, the rank curve, the selection accuracy and regret, and
// which views were chosen. Host code only: what it computes is checked against hand
// computations (tests/eval_summary_test.cpp).
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "trainer/data/views.hpp"
#include "trainer/train/validation.hpp"

namespace nvs::eval {

using train::kThresholds;  // the protocol's 0.2, 0.3, 0.4, 0.5
using ByThreshold = std::array<double, kThresholds.size()>;

// One base view of one object.
struct BaseRecord {
  int base = 0;
  std::vector<float> p;           // NVS-Net's probabilities over the V views
  std::vector<ByThreshold> iou;   // V: the reconstruction of the pair (base, i)
  std::optional<ByThreshold> fixed;  // pix2vox-fixed: the Pix2Vox-style model on (base, fixed_partner)
  // Per view, whether there is an image to take (Pix3D's photographs cover some views only; the
  // selectors choose among those, as the paper's argmax_i A_i p_i); empty: every view.
  std::vector<uint8_t> available;
};

struct ObjectRecord {
  std::string category, id;
  std::vector<BaseRecord> bases;
};

// The selectors, in the table's order: 3d-nvs (argmax p), random (the expectation over the
// other views: the mean of their IoUs, what averaging ever more seeded draws approaches, without
// their noise), farthest, single-view (the pair (base, base): both views the base), oracle,
// pix2vox-fixed (with a Pix2Vox-style model) and rank-2 ... rank-V (the k-th most probable view;
// rank-1 is 3d-nvs).
std::vector<std::string> method_names(int views, bool pix2vox);

// p's views from the most to the least probable; ties by index.
std::vector<int> ranking(std::span<const float> p);
// The record's available views (all when `available` is empty) by p, most probable first.
std::vector<int> ranking(const BaseRecord& r);
// The view farthest from `base` on the sphere (the smallest cosine between the camera
// directions) among the available ones (empty: all); ties by index.
int farthest_view(int base, std::span<const data::View> views, std::span<const uint8_t> available = {});
// The same for several seen views: the view whose largest cosine to any of them is the
// smallest (greedy farthest-point sampling on the sphere).
int farthest_view(std::span<const int> seen, std::span<const data::View> views, std::span<const uint8_t> available = {});
// The other view the pix2vox-fixed comparison pairs with `base` for this object: fixed by the
// object's name and the base, so every run and every model sees the same pairs.
int fixed_partner(std::string_view category, std::string_view id, int base, int views);
// The view a selector picks (not for random or pix2vox-fixed, which are no single view of this
// model); the oracle's is the best by IoU at threshold t, ties by index.
int chosen_view(std::string_view method, const BaseRecord& r, size_t t, std::span<const data::View> views);
// A selector's IoU on one base record at threshold t; random's is the mean over the available
// views other than the base.
double method_iou(std::string_view method, const BaseRecord& r, size_t t, std::span<const data::View> views);

struct Interval {
  double mean = 0, lo = 0, hi = 0;
};
// The mean of `values` and its 95% percentile bootstrap interval from `resamples` resamplings
// with replacement within each stratum (strata[i] is value i's), so every stratum keeps its
// size: the overall mean weighted by object count, resampled per category. Draws fixed by seed.
Interval bootstrap_mean(std::span<const double> values, std::span<const int> strata, int resamples, uint64_t seed);
// [lo, hi], as the JSON holds intervals.
inline nlohmann::ordered_json interval_json(const Interval& i) { return nlohmann::ordered_json{i.lo, i.hi}; }

// The categories of a list of objects (by name, each once) and each object's index among them:
// the strata of bootstrap_mean.
struct Strata {
  std::vector<std::string> categories;
  std::vector<int> of;
};
Strata strata_of(std::span<const std::string> categories);

struct SummaryOptions {
  std::string split = "test";
  size_t threshold = 1;  // the index in kThresholds of the threshold `iou` is at
  bool pix2vox = false;  // records hold `fixed`
  int resamples = 1000;
  uint64_t seed = 0;
};

// The JSON of the issue: {"split", "objects", "bases", "threshold", "methods": {METHOD:
// {"overall": {"iou", "ci95", "iou_by_threshold"}, "categories": {CAT: {"iou", "ci95",
// "objects"}}}}, "paired_differences": {"3d-nvs - random" (and farthest, single-view): {"mean",
// "ci95"}}, "rank_curve": [V], "selection_accuracy", "regret", "view_choice": {CAT: [V]},
// "view_choice_by_base": {CAT: [V][V]}}. An object's value is the mean over its base records;
// categories in name order.
nlohmann::ordered_json summarize(const std::vector<ObjectRecord>& records, std::span<const data::View> views, const SummaryOptions& o);

// The index in kThresholds of the best threshold for 3d-nvs over `records` (the validation
// split's), ties to the lower threshold.
size_t best_threshold(const std::vector<ObjectRecord>& records);

}  // namespace nvs::eval
