#include "metrics_log.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "engine/error.hpp"
#include "trainer/data/file_io.hpp"

namespace nvs::train {

MetricsLog::MetricsLog(std::filesystem::path path, size_t keep) : path_(std::move(path)) {
  std::string kept;
  std::error_code ec;
  if (keep > 0 || std::filesystem::exists(path_, ec)) {
    const std::string text = std::filesystem::exists(path_, ec) ? data::read_file_bytes(path_) : std::string();
    size_t pos = 0;
    while (lines_ < keep) {
      const size_t end = text.find('\n', pos);
      if (end == std::string::npos)
        throw Error(path_.string() + ": " + std::to_string(lines_) + " complete lines, but the checkpoint counted " +
                    std::to_string(keep) + ": not this run's metrics");
      pos = end + 1, ++lines_;
    }
    kept = text.substr(0, pos);
  }
  data::write_file_atomically(path_, kept);
  file_ = std::fopen(path_.c_str(), "ab");
  if (!file_) throw Error(path_.string() + ": cannot append: " + std::strerror(errno));
}

MetricsLog::~MetricsLog() {
  if (file_) std::fclose(file_);
}

void MetricsLog::append(const nlohmann::ordered_json& line) {
  const std::string text = line.dump() + "\n";
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size() || std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0)
    throw Error(path_.string() + ": cannot write: " + std::strerror(errno));
  ++lines_;
}

}  // namespace nvs::train
