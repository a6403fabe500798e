#include "evaluate.hpp"

#include <algorithm>
#include <numeric>
#include <set>

#include "engine/error.hpp"
#include "trainer/data/batches.hpp"
#include "trainer/data/device_batches.hpp"
#include "trainer/data/seeded_random.hpp"
#include "trainer/data/views.hpp"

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

namespace {

// Every object once, in order, as the images are (no augmentation).
data::BatchOptions in_order(int batch, int image_size, int threads) {
  data::BatchOptions bo;
  bo.batch = batch, bo.image_size = image_size, bo.threads = threads;
  bo.shuffle = false, bo.drop_last = false, bo.augment.enabled = false;
  return bo;
}

// The base views of a batch's objects (base_sample each) and the rounds that cover them: in
// round r sample b takes its r-th base (its last again once it has no more, unscored).
struct BatchBases {
  std::vector<std::vector<int>> of;
  size_t rounds = 0;
  BatchBases(const data::Batch& batch, int views, int n) {
    for (int b = 0; b < batch.size; ++b) {
      of.push_back(base_sample(*batch.objects[size_t(b)], views, n));
      rounds = std::max(rounds, of.back().size());
    }
  }
  bool scored(int b, size_t round) const { return round < of[size_t(b)].size(); }
  int base(int b, size_t round) const { return of[size_t(b)][std::min(round, of[size_t(b)].size() - 1)]; }
};

}  // namespace

Records record(Context& ctx, model::NvsModel& nvs, model::NvsModel* pix2vox, const std::vector<const data::ObjectEntry*>& objects,
               int image_size, int voxel_dim, const RecordOptions& o, const std::atomic<bool>& stop) {
  const int B = nvs.batch(), V = nvs.views();
  const int64_t S = int64_t(voxel_dim) * voxel_dim * voxel_dim;
  data::BatchLoader loader(objects, in_order(B, image_size, o.threads));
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
    const BatchBases bases(slot->batch, V, o.bases);
    for (int b = 0; b < n; ++b) out.objects.push_back({slot->batch.objects[size_t(b)]->category, slot->batch.objects[size_t(b)]->id, {}});
    ObjectRecord* first = &out.objects[out.objects.size() - size_t(n)];
    for (size_t round = 0; round < bases.rounds; ++round) {
      std::vector<int> base(size_t(B), 0), partner(size_t(B), 1);
      for (int b = 0; b < n; ++b) {
        base[size_t(b)] = bases.base(b, round);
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
        if (!bases.scored(b, round)) continue;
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

std::vector<SequenceRecord> record_sequences(Context& ctx, model::NvsModel& nvs, const std::vector<const data::ObjectEntry*>& objects,
                                             int image_size, int voxel_dim, const SequenceOptions& o, const std::atomic<bool>& stop) {
  const int B = nvs.batch(), V = nvs.views(), N = o.views;
  if (N < 2 || N > V || N - 1 > nvs.max_seen())
    throw Error("eval: --views " + std::to_string(N) + ": from 2 to " + std::to_string(std::min(V, nvs.max_seen() + 1)) + " views");
  const int64_t S = int64_t(voxel_dim) * voxel_dim * voxel_dim;
  const std::span<const data::View> views = data::view_set(24).first(size_t(V));
  data::BatchLoader loader(objects, in_order(B, image_size, o.threads));
  data::DeviceBatches batches(ctx, loader, B, V, image_size, voxel_dim);
  nvs.set_training(false);
  // Sequences of a selector: per method, random's draws; each is N - 1 steps.
  struct Sequence {
    size_t method;
    int draw;
  };
  std::vector<Sequence> sequences;
  for (size_t m = 0; m < kSequenceMethods.size(); ++m)
    for (int d = 0; d < (kSequenceMethods[m] == "random" ? o.draws : 1); ++d) sequences.push_back({m, d});

  std::vector<SequenceRecord> out;
  batches.start_epoch(0);
  size_t done = 0;
  while (const data::DeviceBatches::Slot* slot = batches.next()) {
    if (stop) break;
    const int n = slot->batch.size;
    const std::vector<float> t = slot->voxels.download();
    // One forward pass given each sample's seen views (samples past n repeat the first's): p and
    // every candidate's IoU at the threshold, per sample.
    std::vector<std::vector<float>> p(static_cast<size_t>(n));
    std::vector<std::vector<double>> iou(static_cast<size_t>(n));
    auto forward = [&](model::SeenViews seen) {
      seen.resize(size_t(B), seen.front());
      Recorder rec(ctx);
      nvs.record_forward(rec, slot->images, seen);
      rec.run();
      const std::vector<float> v = nvs.reconstructions().download(), probs = nvs.probabilities().download();
      for (int b = 0; b < n; ++b) {
        p[size_t(b)].assign(probs.begin() + b * V, probs.begin() + (b + 1) * V);
        iou[size_t(b)].resize(size_t(V));
        const std::span<const float> target(t.data() + size_t(b) * size_t(S), size_t(S));
        for (int i = 0; i < V; ++i)
          iou[size_t(b)][size_t(i)] =
              train::voxel_iou(std::span<const float>(v.data() + (size_t(b) * size_t(V) + size_t(i)) * size_t(S), size_t(S)), target,
                               kThresholds[o.threshold]);
      }
    };
    const BatchBases bases(slot->batch, V, o.bases);
    const size_t first = out.size();
    for (int b = 0; b < n; ++b) {
      SequenceRecord r{slot->batch.objects[size_t(b)]->category, slot->batch.objects[size_t(b)]->id, {}};
      for (auto& curve : r.iou) curve.assign(size_t(N), 0.0);
      out.push_back(std::move(r));
    }
    for (size_t round = 0; round < bases.rounds; ++round) {
      model::SeenViews start(static_cast<size_t>(n));
      for (int b = 0; b < n; ++b) start[size_t(b)] = {bases.base(b, round)};
      forward(start);  // shared by every sequence's first step
      const std::vector<std::vector<float>> p1 = p;
      const std::vector<std::vector<double>> iou1 = iou;
      for (const Sequence& q : sequences) {
        const std::string_view method = kSequenceMethods[q.method];
        model::SeenViews seen = start;
        std::vector<data::SeededRandom> draw;
        for (int b = 0; b < n; ++b)
          draw.emplace_back(data::mix_seed({data::object_hash(out[first + size_t(b)].category, out[first + size_t(b)].id),
                                            uint64_t(seen[size_t(b)][0]), uint64_t(q.draw), 0x736571ull}));  // "seq"
        p = p1, iou = iou1;
        // A sample's weight in its object's mean: each of its bases, and each of random's draws.
        auto add = [&](int b, int at, double value) {
          if (!bases.scored(b, round)) return;
          const double share = 1.0 / double(bases.of[size_t(b)].size()) / (method == "random" ? double(o.draws) : 1.0);
          out[first + size_t(b)].iou[q.method][size_t(at)] += share * value;
        };
        for (int b = 0; b < n; ++b) add(b, 0, iou[size_t(b)][size_t(seen[size_t(b)][0])]);  // the base alone (with itself)
        for (int k = 1; k < N; ++k) {
          if (k > 1) forward(seen);
          for (int b = 0; b < n; ++b) {
            std::vector<int>& s = seen[size_t(b)];
            const int next = next_view(method, s, p[size_t(b)], iou[size_t(b)], views, draw[size_t(b)]);
            add(b, k, step_iou(method, s, next, iou[size_t(b)]));
            s.push_back(next);
          }
        }
        if (stop) break;
      }
    }
    done += size_t(n);
    if (o.progress) o.progress(done, objects.size());
  }
  return out;
}

}  // namespace nvs::eval
