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

double Result::rate(const std::string& unit) const {
  if (unit == "gflops") return gflops.value_or(0);
  if (unit == "gbps") return gbps.value_or(0);
  return extra.contains(unit) && extra[unit].is_number() ? extra[unit].get<double>() : 0;
}

namespace {

const char* unit_text(const std::string& unit) {
  return unit == "gflops" ? "GFLOP/s" : unit == "gbps" ? "GB/s" : unit == "views_per_s" ? "views/s" : unit.c_str();
}
bool met(const Result& r) { return r.rate(r.target->unit) >= r.target->min; }
// A result's rate as a multiple of its target: how much room the sitting left.
double margin(const Result& r) { return r.rate(r.target->unit) / r.target->min; }

}  // namespace

bool Suite::targets_apply() const { return ctx_.profile().name.find("llvmpipe") != std::string::npos; }

void Suite::add(Result r) {
  if (!targets_apply()) r.target.reset();
  std::printf("%-18s %-16s %-22s %10.3f ms", r.name.c_str(), r.pass.c_str(), r.shape.c_str(), r.median_ms);
  if (r.gflops) std::printf(" %9.2f GFLOP/s", *r.gflops);
  if (r.gbps) std::printf(" %9.2f GB/s", *r.gbps);
  if (r.reference) std::printf("   %s %.3f ms (x%.2f)", r.reference->name.c_str(), r.reference->median_ms, r.reference->median_ms / r.median_ms);
  for (auto& [k, v] : r.extra.items()) std::printf("   %s %s", k.c_str(), v.dump().c_str());
  if (r.target) std::printf("   target >= %g %s: %s", r.target->min, unit_text(r.target->unit), met(r) ? "met" : "NOT MET");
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
    if (r.target) j["target"] = {{"unit", r.target->unit}, {"min", r.target->min}, {"met", met(r)}};
    out["results"].push_back(j);
  }
  out["skipped"] = skipped_;
  if (targets_apply()) {
    const Tally t = tally();
    out["targets"] = {{"rows", t.rows}, {"met", t.met}};
  }
  return out;
}

Suite::Tally Suite::tally() const {
  Tally t;
  for (auto& r : results_) {
    if (!r.target) continue;
    ++t.rows, t.met += met(r);
    if (!t.closest || margin(r) < margin(*t.closest)) t.closest = &r;
  }
  return t;
}

void Suite::print_targets() const {
  const Tally t = tally();
  if (!t.rows) return;
  for (auto& r : results_)
    if (r.target && !met(r))
      std::printf("target not met: %s %s %s: %.2f %s against %g\n", r.name.c_str(), r.pass.c_str(), r.shape.c_str(),
                  r.rate(r.target->unit), unit_text(r.target->unit), r.target->min);
  const Result& c = *t.closest;
  std::printf("targets (the issues' floors on lavapipe): %d of %d results met them; closest: %s %s %s at %.2f %s against %g (x%.2f)\n",
              t.met, t.rows, c.name.c_str(), c.pass.c_str(), c.shape.c_str(), c.rate(c.target->unit), unit_text(c.target->unit),
              c.target->min, margin(c));
}

}  // namespace nvs::bench
