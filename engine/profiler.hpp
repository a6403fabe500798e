#pragma once
// Per-kernel GPU time from timestamp queries, printed as a table at exit when NVS_PROFILE=1.
#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

namespace nvs {

class Profiler {
 public:
  explicit Profiler(bool enabled) : enabled_(enabled) {}
  bool enabled() const { return enabled_; }
  void add(const std::string& kernel, double microseconds);
  // calls, total ms, mean us per kernel, slowest first.
  void print(std::FILE* out) const;

  struct Entry {
    uint64_t calls = 0;
    double total_us = 0;
  };
  std::map<std::string, Entry> entries() const;

 private:
  bool enabled_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

}  // namespace nvs
