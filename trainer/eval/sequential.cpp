#include "sequential.hpp"

#include <algorithm>

#include "engine/error.hpp"
#include "trainer/eval/summary.hpp"

namespace nvs::eval {

namespace {

bool seen_already(std::span<const int> seen, int v) { return std::find(seen.begin(), seen.end(), v) != seen.end(); }

size_t method_index(std::string_view method) {
  for (size_t m = 0; m < kSequenceMethods.size(); ++m)
    if (kSequenceMethods[m] == method) return m;
  throw Error("eval: '" + std::string(method) + "' is no sequential selector");
}

}  // namespace

int next_view(std::string_view method, std::span<const int> seen, std::span<const float> p, std::span<const double> iou,
              std::span<const data::View> views, data::SeededRandom& draw) {
  std::vector<int> unseen;
  for (int i = 0; i < int(views.size()); ++i)
    if (!seen_already(seen, i)) unseen.push_back(i);
  if (unseen.empty() || seen.empty()) throw Error("eval: no view left to take next");
  switch (method_index(method)) {
    case 0:  // 3d-nvs
      return *std::max_element(unseen.begin(), unseen.end(), [&](int a, int b) { return p[size_t(a)] < p[size_t(b)]; });
    case 1:  // random
      return unseen[size_t(draw.below(unseen.size()))];
    case 2:  // farthest: its largest cosine to a seen view is the smallest
      return farthest_view(seen, views);
    default:  // oracle
      return *std::max_element(unseen.begin(), unseen.end(), [&](int a, int b) { return iou[size_t(a)] < iou[size_t(b)]; });
  }
}

double step_iou(std::string_view method, std::span<const int> seen, int chosen, std::span<const double> iou) {
  if (method != "random") return iou[size_t(chosen)];
  double sum = 0;
  int n = 0;
  for (int i = 0; i < int(iou.size()); ++i)
    if (!seen_already(seen, i)) sum += iou[size_t(i)], ++n;
  return n ? sum / n : 0.0;
}

nlohmann::ordered_json summarize_sequences(const std::vector<SequenceRecord>& records, double threshold, int draws, int resamples,
                                           uint64_t seed) {
  if (records.empty()) throw Error("eval: no objects for the sequential selection");
  const size_t N = records.front().iou.front().size();
  std::vector<std::string> names;
  for (const SequenceRecord& r : records) {
    for (const std::vector<double>& curve : r.iou)
      if (curve.size() != N) throw Error("eval: object " + r.category + "/" + r.id + " has a sequence of another length");
    names.push_back(r.category);
  }
  const Strata strata = strata_of(names);
  auto column = [&](size_t m, size_t n) {
    std::vector<double> v;
    for (const SequenceRecord& r : records) v.push_back(r.iou[m][n]);
    return v;
  };
  nlohmann::ordered_json views = nlohmann::ordered_json::array();
  for (size_t n = 0; n < N; ++n) views.push_back(n + 1);
  nlohmann::ordered_json j{{"views", views}, {"objects", records.size()}, {"threshold", threshold}, {"draws", draws},
                           {"methods", nlohmann::ordered_json::object()}};
  for (size_t m = 0; m < kSequenceMethods.size(); ++m) {
    nlohmann::ordered_json iou = nlohmann::ordered_json::array(), ci = nlohmann::ordered_json::array();
    for (size_t n = 0; n < N; ++n) {
      const Interval i = bootstrap_mean(column(m, n), strata.of, resamples, data::mix_seed({seed, 0x736571ull, m, n}));  // "seq"
      iou.push_back(i.mean), ci.push_back(interval_json(i));
    }
    j["methods"][std::string(kSequenceMethods[m])] = {{"iou", iou}, {"ci95", ci}};
  }
  nlohmann::ordered_json paired = nlohmann::ordered_json::object();
  for (size_t other : {method_index("random"), method_index("farthest")}) {
    nlohmann::ordered_json mean = nlohmann::ordered_json::array(), ci = nlohmann::ordered_json::array();
    for (size_t n = 0; n < N; ++n) {
      std::vector<double> d = column(0, n);
      const std::vector<double> o = column(other, n);
      for (size_t i = 0; i < d.size(); ++i) d[i] -= o[i];
      const Interval i = bootstrap_mean(d, strata.of, resamples, data::mix_seed({seed, 0x70616972ull, other, n}));  // "pair"
      mean.push_back(i.mean), ci.push_back(interval_json(i));
    }
    paired["3d-nvs - " + std::string(kSequenceMethods[other])] = {{"mean", mean}, {"ci95", ci}};
  }
  j["paired_differences"] = paired;
  return j;
}

}  // namespace nvs::eval
