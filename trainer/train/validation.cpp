#include "validation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "kernels/elementwise.hpp"
#include "trainer/data/seeded_random.hpp"

namespace nvs::train {

namespace {

uint64_t name_hash(const data::ObjectEntry& e) { return data::object_hash(e.category, e.id); }

}  // namespace

double voxel_iou(std::span<const float> pred, std::span<const float> target, float threshold) {
  int64_t inter = 0, uni = 0;
  for (size_t i = 0; i < pred.size(); ++i) {
    const bool p = pred[i] >= threshold, t = target[i] > 0.5f;
    inter += p && t;
    uni += p || t;
  }
  return uni == 0 ? 1.0 : double(inter) / double(uni);
}

int validation_base(const data::ObjectEntry& object, int views) { return int(name_hash(object) % uint64_t(views)); }

int validation_partner(const data::ObjectEntry& object, int views) {
  const int offset = 1 + int(data::mix64(name_hash(object)) % uint64_t(views - 1));
  return (validation_base(object, views) + offset) % views;
}

nlohmann::ordered_json Validation::to_json(model::Mode mode) const {
  auto at = [](const std::array<double, 4>& a) { return a[kReportedThreshold]; };
  nlohmann::ordered_json by_threshold = nlohmann::ordered_json::object();
  for (size_t t = 0; t < kThresholds.size(); ++t) {
    char key[8];
    std::snprintf(key, sizeof key, "%.1f", double(kThresholds[t]));
    by_threshold[key] = selected[t];
  }
  nlohmann::ordered_json j{{"val_objects", objects}, {"val_iou", at(selected)}, {"val_iou_by_threshold", by_threshold}};
  if (mode == model::Mode::Nvs) {
    j["val_iou_weighted"] = at(weighted);
    j["val_iou_uniform"] = at(uniform);
    j["val_iou_random"] = at(random);
    j["val_p_entropy"] = entropy;
    j["val_base_top"] = base_top;
  }
  return j;
}

void gather_pairs(Recorder& rec, const Tensor& all, const std::vector<int>& first, const std::vector<int>& second, const Tensor& pair) {
  for (size_t b = 0; b < first.size(); ++b) {
    const Tensor views = all.slice(int64_t(b), int64_t(b) + 1).reshape({all.size(1), all.size(2), all.size(3), all.size(4)});
    const Tensor out = pair.slice(int64_t(b), int64_t(b) + 1).reshape({2, all.size(2), all.size(3), all.size(4)});
    kernels::copy(rec, views.slice(first[b], first[b] + 1), out.slice(0, 1));
    kernels::copy(rec, views.slice(second[b], second[b] + 1), out.slice(1, 2));
  }
}

Validation validate(Context& ctx, model::NvsModel& model, data::DeviceBatches& batches, const Tensor& pair_images,
                    const std::atomic<bool>& stop) {
  const bool nvs = !pair_images.defined();
  const int B = model.batch(), V = model.views();
  const int64_t S = model.reconstructions().numel() / (int64_t(B) * V);
  Validation out;
  model.set_training(false);
  batches.start_epoch(0);
  while (const data::DeviceBatches::Slot* slot = batches.next()) {
    if (stop) break;
    const int n = slot->batch.size, all_views = int(slot->images.size(1));
    std::vector<int> base(size_t(B), 0), partner(size_t(B), 1);
    for (int b = 0; b < n; ++b) {
      base[size_t(b)] = validation_base(*slot->batch.objects[size_t(b)], all_views);
      partner[size_t(b)] = validation_partner(*slot->batch.objects[size_t(b)], all_views);
    }
    Recorder rec(ctx);
    if (nvs) {
      model.record_forward(rec, slot->images, base);
    } else {
      gather_pairs(rec, slot->images, base, partner, pair_images);
      model.record_forward(rec, pair_images, std::vector<int>(size_t(B), 0));
    }
    rec.run();
    const std::vector<float> v = model.reconstructions().download(), p = model.probabilities().download();
    const std::vector<float> t = slot->voxels.download();
    std::vector<float> mix(static_cast<size_t>(S));
    for (int b = 0; b < n; ++b) {
      const std::span<const float> target(t.data() + size_t(b) * size_t(S), size_t(S));
      auto pair = [&](int i) { return std::span<const float>(v.data() + (size_t(b) * size_t(V) + size_t(i)) * size_t(S), size_t(S)); };
      const float* pb = p.data() + size_t(b) * size_t(V);
      const int choice = nvs ? int(std::max_element(pb, pb + V) - pb) : 1;
      auto mixed = [&](auto weight) {
        std::fill(mix.begin(), mix.end(), 0.0f);
        for (int i = 0; i < V; ++i)
          for (int64_t s = 0; s < S; ++s) mix[size_t(s)] += weight(i) * pair(i)[size_t(s)];
        return std::span<const float>(mix);
      };
      for (size_t k = 0; k < kThresholds.size(); ++k) out.selected[k] += voxel_iou(pair(choice), target, kThresholds[k]);
      if (nvs) {
        for (int i = 0; i < V; ++i)
          for (size_t k = 0; k < kThresholds.size(); ++k) out.random[k] += voxel_iou(pair(i), target, kThresholds[k]) / V;
        mixed([&](int i) { return pb[i]; });
        for (size_t k = 0; k < kThresholds.size(); ++k) out.weighted[k] += voxel_iou(mix, target, kThresholds[k]);
        mixed([&](int) { return 1.0f / float(V); });
        for (size_t k = 0; k < kThresholds.size(); ++k) out.uniform[k] += voxel_iou(mix, target, kThresholds[k]);
        for (int i = 0; i < V; ++i)
          if (pb[i] > 0) out.entropy -= double(pb[i]) * std::log(double(pb[i]));
        out.base_top += choice == base[size_t(b)] ? 1.0 : 0.0;
      }
      ++out.objects;
    }
  }
  model.set_training(true);
  if (out.objects > 0) {
    const double n = double(out.objects);
    for (auto* a : {&out.selected, &out.weighted, &out.uniform, &out.random})
      for (double& x : *a) x /= n;
    out.entropy /= n, out.base_top /= n;
  }
  return out;
}

}  // namespace nvs::train
