#include "bench.hpp"

#include <algorithm>
#include <cstdio>

namespace nvs::bench {

double median_ms(int runs, const std::function<void()>& fn) {
  fn();
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t.size() % 2 ? t[t.size() / 2] : 0.5 * (t[t.size() / 2 - 1] + t[t.size() / 2]);
}

bool Suite::wanted(const std::string& name, const std::string& pass) const {
  return std::regex_search(name + ":" + pass, opts_.filter);
}

bool Suite::shape_wanted(const std::string& shape) const { return std::regex_search(shape, opts_.shape); }

bool Suite::wanted(const std::string& name, std::initializer_list<const char*> passes) const {
  for (const char* p : passes)
    if (wanted(name, p)) return true;
  return false;
}

void Suite::add(Result r) {
  std::printf("%-18s %-16s %-22s %10.3f ms", r.name.c_str(), r.pass.c_str(), r.shape.c_str(), r.median_ms);
  if (r.gflops) std::printf(" %9.2f GFLOP/s", *r.gflops);
  if (r.gbps) std::printf(" %9.2f GB/s", *r.gbps);
  if (r.reference) std::printf("   %s %.3f ms (x%.2f)", r.reference->name.c_str(), r.reference->median_ms, r.reference->median_ms / r.median_ms);
  for (auto& [k, v] : r.extra.items()) std::printf("   %s %s", k.c_str(), v.dump().c_str());
  std::printf("\n");
  std::fflush(stdout);
  results_.push_back(std::move(r));
}

void Suite::skip(const std::string& name, const std::string& pass, const std::string& shape, const std::string& reason) {
  std::printf("%-18s %-16s %-22s skipped: %s\n", name.c_str(), pass.c_str(), shape.c_str(), reason.c_str());
  std::fflush(stdout);
  skipped_.push_back({{"name", name}, {"pass", pass}, {"shape", shape}, {"reason", reason}});
}

nlohmann::json Suite::json() const {
  nlohmann::json out = {{"device", ctx_.profile().name}, {"device_type", device_type_name(ctx_.profile().type)},
                        {"driver", ctx_.profile().driver}, {"results", nlohmann::json::array()}};
  for (auto& r : results_) {
    nlohmann::json j = {{"name", r.name}, {"pass", r.pass}, {"shape", r.shape}, {"median_ms", r.median_ms}, {"runs", r.runs}};
    if (r.gflops) j["gflops"] = *r.gflops;
    if (r.gbps) j["gbps"] = *r.gbps;
    if (r.reference) j["reference"] = {{"name", r.reference->name}, {"median_ms", r.reference->median_ms}};
    j.update(r.extra);
    out["results"].push_back(j);
  }
  out["skipped"] = skipped_;
  return out;
}

}  // namespace nvs::bench
