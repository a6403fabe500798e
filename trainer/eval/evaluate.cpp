#include "evaluate.hpp"

#include <algorithm>
#include <numeric>
#include <set>

#include "trainer/data/batches.hpp"
#include "trainer/data/device_batches.hpp"
#include "trainer/data/seeded_random.hpp"

namespace nvs::eval {

std::vector<int> base_sample(const data::ObjectEntry& object, int views, int n) {
  std::vector<int> all(static_cast<size_t>(views));
  std::iota(all.begin(), all.end(), 0);
  if (!object.available.empty()) {
    std::erase_if(all, [&](int v) { return !object.available[size_t(v)]; });
    return all;
  }
  if (n <= 0 || n >= views) return all;
  data::SeededRandom draw(data::mix_seed({data::object_hash(object.category, object.id), 0x6261736573ull}));  // "bases"
  for (size_t i = 0; i + 1 < all.size(); ++i) std::swap(all[i], all[i + size_t(draw.below(all.size() - i))]);
  all.resize(size_t(n));
  std::sort(all.begin(), all.end());
  return all;
}

Records record(Context& ctx, model::NvsModel& nvs, model::NvsModel* pix2vox, const std::vector<const data::ObjectEntry*>& objects,
               int image_size, int voxel_dim, const RecordOptions& o, const std::atomic<bool>& stop) {
  const int B = nvs.batch(), V = nvs.views();
  const int64_t S = int64_t(voxel_dim) * voxel_dim * voxel_dim;
  data::BatchOptions bo;
  bo.batch = B, bo.image_size = image_size, bo.threads = o.threads;
  bo.shuffle = false, bo.drop_last = false, bo.augment.enabled = false;
  data::BatchLoader loader(objects, bo);
  data::DeviceBatches batches(ctx, loader, B, V, image_size, voxel_dim);
  Tensor pairs = pix2vox ? Tensor::empty(ctx, {B, 2, 3, image_size, image_size}) : Tensor();
  nvs.set_training(false);
  if (pix2vox) pix2vox->set_training(false);

  Records out;
  std::set<std::string> sampled_categories;
  batches.start_epoch(0);
  size_t done = 0;
  while (const data::DeviceBatches::Slot* slot = batches.next()) {
    if (stop) break;
    const int n = slot->batch.size;
    const std::vector<float> t = slot->voxels.download();
    std::vector<std::vector<int>> sample(static_cast<size_t>(n));
    size_t rounds = 0;
    for (int b = 0; b < n; ++b) {
      const data::ObjectEntry& e = *slot->batch.objects[size_t(b)];
      sample[size_t(b)] = base_sample(e, V, o.bases);
      rounds = std::max(rounds, sample[size_t(b)].size());
      out.objects.push_back({e.category, e.id, {}});
    }
    ObjectRecord* first = &out.objects[out.objects.size() - size_t(n)];
    for (size_t round = 0; round < rounds; ++round) {
      std::vector<int> base(size_t(B), 0), partner(size_t(B), 1);
      for (int b = 0; b < n; ++b) {
        const std::vector<int>& s = sample[size_t(b)];
        base[size_t(b)] = s[std::min(round, s.size() - 1)];
        partner[size_t(b)] = fixed_partner(first[b].category, first[b].id, base[size_t(b)], V);
      }
      Recorder rec(ctx);
      nvs.record_forward(rec, slot->images, base);
      if (pix2vox) {
        train::gather_pairs(rec, slot->images, base, partner, pairs);
        pix2vox->record_forward(rec, pairs, std::vector<int>(size_t(B), 0));
      }
      rec.run();
      const std::vector<float> v = nvs.reconstructions().download(), p = nvs.probabilities().download();
      const std::vector<float> fixed = pix2vox ? pix2vox->reconstructions().download() : std::vector<float>();
      for (int b = 0; b < n; ++b) {
        if (round >= sample[size_t(b)].size()) continue;
        const std::span<const float> target(t.data() + size_t(b) * size_t(S), size_t(S));
        auto volume = [&](const std::vector<float>& all, int pair, int pairs_per_sample) {
          return std::span<const float>(all.data() + (size_t(b) * size_t(pairs_per_sample) + size_t(pair)) * size_t(S), size_t(S));
        };
        BaseRecord r;
        r.base = base[size_t(b)];
        r.p.assign(p.begin() + b * V, p.begin() + (b + 1) * V);
        r.available = slot->batch.objects[size_t(b)]->available;
        for (int i = 0; i < V; ++i) {
          ByThreshold iou{};
          for (size_t k = 0; k < kThresholds.size(); ++k) iou[k] = train::voxel_iou(volume(v, i, V), target, kThresholds[k]);
          r.iou.push_back(iou);
        }
        if (pix2vox) {
          ByThreshold iou{};
          for (size_t k = 0; k < kThresholds.size(); ++k) iou[k] = train::voxel_iou(volume(fixed, 1, 2), target, kThresholds[k]);
          r.fixed = iou;
        }
        const data::ObjectEntry* e = slot->batch.objects[size_t(b)];
        if (round == 0 && int(out.samples.size()) < o.samples && sampled_categories.insert(e->category).second) {
          Sample s{e, r, voxel_dim, {}};
          for (int i = 0; i < V; ++i) s.volumes.emplace_back(volume(v, i, V).begin(), volume(v, i, V).end());
          out.samples.push_back(std::move(s));
        }
        first[b].bases.push_back(std::move(r));
      }
    }
    done += size_t(n);
    if (o.progress) o.progress(done, objects.size());
  }
  return out;
}

}  // namespace nvs::eval
