#include "summary.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "engine/error.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/seeded_random.hpp"

namespace nvs::eval {

namespace {

constexpr std::string_view kRankPrefix = "rank-";

std::string threshold_key(size_t t) {
  char key[8];
  std::snprintf(key, sizeof key, "%.1f", double(kThresholds[t]));
  return key;
}

double mean(std::span<const double> v) { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); }

}  // namespace

std::vector<std::string> method_names(int views, bool pix2vox) {
  std::vector<std::string> m{"3d-nvs", "random", "farthest", "single-view", "oracle"};
  if (pix2vox) m.push_back("pix2vox-fixed");
  for (int k = 2; k <= views; ++k) m.push_back(std::string(kRankPrefix) + std::to_string(k));
  return m;
}

std::vector<int> ranking(std::span<const float> p) {
  std::vector<int> r(p.size());
  std::iota(r.begin(), r.end(), 0);
  std::stable_sort(r.begin(), r.end(), [&](int a, int b) { return p[size_t(a)] > p[size_t(b)]; });
  return r;
}

std::vector<int> ranking(const BaseRecord& r) {
  std::vector<int> order = ranking(r.p);
  if (!r.available.empty()) std::erase_if(order, [&](int v) { return !r.available[size_t(v)]; });
  return order;
}

int farthest_view(int base, std::span<const data::View> views, std::span<const uint8_t> available) {
  return farthest_view(std::span<const int>(&base, 1), views, available);
}

int farthest_view(std::span<const int> seen, std::span<const data::View> views, std::span<const uint8_t> available) {
  int best = -1;
  float lowest = 2.0f;
  for (size_t i = 0; i < views.size(); ++i) {
    if (std::find(seen.begin(), seen.end(), int(i)) != seen.end() || !(available.empty() || available[i])) continue;
    const glm::vec3 at = data::camera_position(views[i], 1.0f);
    float nearest = -2.0f;
    for (int v : seen) nearest = std::max(nearest, glm::dot(at, data::camera_position(views[size_t(v)], 1.0f)));
    if (nearest < lowest - 1e-6f) lowest = nearest, best = int(i);
  }
  return best;
}

int fixed_partner(std::string_view category, std::string_view id, int base, int views) {
  const uint64_t h = data::mix_seed({data::object_hash(category, id), uint64_t(base)});
  return (base + 1 + int(h % uint64_t(views - 1))) % views;
}

int chosen_view(std::string_view method, const BaseRecord& r, size_t t, std::span<const data::View> views) {
  const std::vector<int> ranked = ranking(r);
  if (method == "3d-nvs") return ranked.front();
  if (method == "farthest") return farthest_view(r.base, views, r.available);
  if (method == "single-view") return r.base;
  if (method == "oracle") {
    int best = ranked.front();
    for (int i : ranked)
      if (r.iou[size_t(i)][t] > r.iou[size_t(best)][t] || (r.iou[size_t(i)][t] == r.iou[size_t(best)][t] && i < best)) best = i;
    return best;
  }
  if (method.substr(0, kRankPrefix.size()) == kRankPrefix) {
    const int k = std::stoi(std::string(method.substr(kRankPrefix.size())));
    if (k < 1 || size_t(k) > ranked.size()) throw Error("eval: no " + std::string(method) + " among " + std::to_string(ranked.size()) + " views");
    return ranked[size_t(k - 1)];
  }
  throw Error("eval: '" + std::string(method) + "' picks no single view");
}

double method_iou(std::string_view method, const BaseRecord& r, size_t t, std::span<const data::View> views) {
  if (method == "random") {
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < r.iou.size(); ++i)
      if (int(i) != r.base && (r.available.empty() || r.available[i])) sum += r.iou[i][t], ++n;
    if (n == 0) throw Error("eval: a base record with no other view available");
    return sum / double(n);
  }
  if (method == "pix2vox-fixed") {
    if (!r.fixed) throw Error("eval: no pix2vox-fixed reconstruction in the records");
    return (*r.fixed)[t];
  }
  return r.iou[size_t(chosen_view(method, r, t, views))][t];
}

Interval bootstrap_mean(std::span<const double> values, std::span<const int> strata, int resamples, uint64_t seed) {
  Interval out;
  out.mean = mean(values);
  if (values.empty()) return out;
  std::map<int, std::vector<double>> groups;
  for (size_t i = 0; i < values.size(); ++i) groups[strata[i]].push_back(values[i]);
  data::SeededRandom draw(seed);
  std::vector<double> means(size_t(std::max(1, resamples)));
  for (double& m : means) {
    double sum = 0;
    for (const auto& [s, g] : groups)
      for (size_t j = 0; j < g.size(); ++j) sum += g[draw.below(g.size())];
    m = sum / double(values.size());
  }
  std::sort(means.begin(), means.end());
  // Percentiles by linear interpolation between order statistics (numpy's default).
  auto percentile = [&](double q) {
    const double x = q * double(means.size() - 1);
    const size_t i = size_t(std::floor(x));
    const size_t j = std::min(i + 1, means.size() - 1);
    return means[i] + (x - double(i)) * (means[j] - means[i]);
  };
  out.lo = percentile(0.025), out.hi = percentile(0.975);
  return out;
}

Strata strata_of(std::span<const std::string> categories) {
  Strata s;
  s.categories.assign(categories.begin(), categories.end());
  std::sort(s.categories.begin(), s.categories.end());
  s.categories.erase(std::unique(s.categories.begin(), s.categories.end()), s.categories.end());
  for (const std::string& c : categories)
    s.of.push_back(int(std::lower_bound(s.categories.begin(), s.categories.end(), c) - s.categories.begin()));
  return s;
}

nlohmann::ordered_json summarize(const std::vector<ObjectRecord>& records, std::span<const data::View> views, const SummaryOptions& o) {
  if (records.empty()) throw Error("eval: the " + o.split + " split has no objects");
  const int V = int(views.size());
  // The ranks every record has: V, or fewer where some views have no image (Pix3D).
  size_t ranks = size_t(V);
  for (const ObjectRecord& r : records)
    for (const BaseRecord& b : r.bases) ranks = std::min(ranks, ranking(b).size());
  const std::vector<std::string> methods = method_names(int(ranks), o.pix2vox);
  std::vector<std::string> names;
  for (const ObjectRecord& r : records) {
    if (r.bases.empty()) throw Error("eval: object " + r.category + "/" + r.id + " has no base view evaluated");
    names.push_back(r.category);
  }
  const Strata strata = strata_of(names);
  const std::vector<std::string>& categories = strata.categories;
  const std::vector<int>& stratum = strata.of;

  // An object's value of f: the mean over its base records.
  auto per_object = [&](auto f) {
    std::vector<double> v;
    for (const ObjectRecord& r : records) {
      double sum = 0;
      for (const BaseRecord& b : r.bases) sum += f(b);
      v.push_back(sum / double(r.bases.size()));
    }
    return v;
  };

  size_t bases = 0;
  for (const ObjectRecord& r : records) bases += r.bases.size();
  nlohmann::ordered_json j{{"split", o.split},
                           {"objects", records.size()},
                           {"bases", bases},
                           {"threshold", kThresholds[o.threshold]},
                           {"methods", nlohmann::ordered_json::object()}};
  for (size_t m = 0; m < methods.size(); ++m) {
    const std::string& name = methods[m];
    const uint64_t seed = data::mix_seed({o.seed, m});
    const std::vector<double> v = per_object([&](const BaseRecord& b) { return method_iou(name, b, o.threshold, views); });
    const Interval all = bootstrap_mean(v, stratum, o.resamples, seed);
    nlohmann::ordered_json by_t = nlohmann::ordered_json::object();
    for (size_t t = 0; t < kThresholds.size(); ++t)
      by_t[threshold_key(t)] = mean(per_object([&](const BaseRecord& b) { return method_iou(name, b, t, views); }));
    nlohmann::ordered_json cats = nlohmann::ordered_json::object();
    for (size_t c = 0; c < categories.size(); ++c) {
      std::vector<double> in;
      for (size_t i = 0; i < v.size(); ++i)
        if (stratum[i] == int(c)) in.push_back(v[i]);
      const Interval ci = bootstrap_mean(in, std::vector<int>(in.size(), 0), o.resamples, data::mix_seed({seed, c + 1}));
      cats[categories[c]] = {{"iou", ci.mean}, {"ci95", interval_json(ci)}, {"objects", in.size()}};
    }
    j["methods"][name] = {{"overall", {{"iou", all.mean}, {"ci95", interval_json(all)}, {"iou_by_threshold", by_t}}},
                          {"categories", cats}};
  }

  // 3D-NVS against each baseline of the same model, object by object: the intervals of two
  // means overlap long before their paired difference's interval reaches 0, since an object
  // hard for one selector is hard for all.
  nlohmann::ordered_json paired = nlohmann::ordered_json::object();
  for (const char* other : {"random", "farthest", "single-view"}) {
    const std::vector<double> d = per_object([&](const BaseRecord& b) {
      return method_iou("3d-nvs", b, o.threshold, views) - method_iou(other, b, o.threshold, views);
    });
    const Interval i = bootstrap_mean(d, stratum, o.resamples, data::mix_seed({o.seed, 0x70616972ull, uint64_t(paired.size())}));
    paired[std::string("3d-nvs - ") + other] = {{"mean", i.mean}, {"ci95", interval_json(i)}};
  }
  j["paired_differences"] = paired;

  nlohmann::ordered_json curve = nlohmann::ordered_json::array();
  for (size_t k = 0; k < ranks; ++k)
    curve.push_back(mean(per_object([&](const BaseRecord& b) { return b.iou[size_t(ranking(b)[k])][o.threshold]; })));
  j["rank_curve"] = curve;
  j["selection_accuracy"] = mean(per_object([&](const BaseRecord& b) {
    const int choice = chosen_view("3d-nvs", b, o.threshold, views);
    return b.iou[size_t(choice)][o.threshold] >= b.iou[size_t(chosen_view("oracle", b, o.threshold, views))][o.threshold] ? 1.0 : 0.0;
  }));
  j["regret"] = mean(per_object([&](const BaseRecord& b) {
    return method_iou("oracle", b, o.threshold, views) - method_iou("3d-nvs", b, o.threshold, views);
  }));
  nlohmann::ordered_json choice = nlohmann::ordered_json::object(), by_base = nlohmann::ordered_json::object();
  for (const std::string& c : categories) {
    std::vector<int64_t> counts(size_t(V), 0);
    std::vector<std::vector<int64_t>> counts_by_base(size_t(V), std::vector<int64_t>(size_t(V), 0));
    for (const ObjectRecord& r : records)
      if (r.category == c)
        for (const BaseRecord& b : r.bases) {
          const int v = chosen_view("3d-nvs", b, o.threshold, views);
          ++counts[size_t(v)], ++counts_by_base[size_t(b.base)][size_t(v)];
        }
    choice[c] = counts, by_base[c] = counts_by_base;
  }
  j["view_choice"] = choice;
  j["view_choice_by_base"] = by_base;
  return j;
}

size_t best_threshold(const std::vector<ObjectRecord>& records) {
  size_t best = 0;
  double best_iou = -1;
  for (size_t t = 0; t < kThresholds.size(); ++t) {
    double sum = 0;
    size_t n = 0;
    for (const ObjectRecord& r : records)
      for (const BaseRecord& b : r.bases) sum += b.iou[size_t(ranking(b.p).front())][t], ++n;
    const double m = n ? sum / double(n) : 0.0;
    if (m > best_iou + 1e-12) best_iou = m, best = t;
  }
  return best;
}

}  // namespace nvs::eval
