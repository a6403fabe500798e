#pragma once
// RUN/metrics.jsonl: one JSON object per line, appended and flushed as training goes. A
// checkpoint records how many lines were written when it was saved; resuming from it keeps
// exactly those (rewritten atomically) and appends from there, so a run killed anywhere and
// resumed has neither gaps nor repeated steps.
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace nvs::train {

class MetricsLog {
 public:
  // Opens `path` for appending after its first `keep` lines (0: a new, empty log). An existing
  // file with fewer lines than `keep` is an error naming it (it is not the run's).
  MetricsLog(std::filesystem::path path, size_t keep);
  ~MetricsLog();
  MetricsLog(const MetricsLog&) = delete;
  MetricsLog& operator=(const MetricsLog&) = delete;

  void append(const nlohmann::ordered_json& line);  // flushed and fsynced: the checkpoint after it may count it
  size_t lines() const { return lines_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  size_t lines_ = 0;
};

}  // namespace nvs::train
