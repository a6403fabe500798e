#include "profiler.hpp"

#include <algorithm>
#include <vector>

namespace nvs {

void Profiler::add(const std::string& kernel, double us) {
  std::lock_guard lock(mutex_);
  Entry& e = entries_[kernel];
  e.calls++;
  e.total_us += us;
}

std::map<std::string, Profiler::Entry> Profiler::entries() const {
  std::lock_guard lock(mutex_);
  return entries_;
}

void Profiler::print(std::FILE* out) const {
  auto all = entries();
  std::vector<std::pair<std::string, Entry>> rows(all.begin(), all.end());
  std::sort(rows.begin(), rows.end(), [](auto& a, auto& b) { return a.second.total_us > b.second.total_us; });
  std::fprintf(out, "%-28s %10s %12s %12s\n", "kernel", "calls", "total ms", "mean us");
  for (auto& [name, e] : rows)
    std::fprintf(out, "%-28s %10llu %12.3f %12.1f\n", name.c_str(), static_cast<unsigned long long>(e.calls),
                 e.total_us / 1000.0, e.total_us / double(e.calls));
}

}  // namespace nvs
