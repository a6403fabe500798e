#pragma once
// A one-line progress bar on stderr, drawn only when stderr is a terminal (logs and CI stay
// clean), at most ten times a second: label, bar, done/total, a caller's figures, ETA.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace nvs::cli {

class Progress {
 public:
  Progress(std::string label, size_t total) : label_(std::move(label)), total_(total), tty_(::isatty(2)) {}
  ~Progress() { finish(); }

  void update(size_t done, const std::string& figures = "") {
    if (!tty_) return;
    auto now = std::chrono::steady_clock::now();
    if (done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const int width = 28, filled = total_ ? int(double(width) * double(done) / double(total_)) : width;
    std::string bar(size_t(filled), '#');
    bar.resize(size_t(width), ' ');
    std::string eta = "--:--";
    if (done > 0 && done < total_) {
      const int s = int(elapsed / double(done) * double(total_ - done));
      char b[16];
      std::snprintf(b, sizeof b, "%d:%02d", s / 60, s % 60);
      eta = b;
    }
    std::fprintf(stderr, "\r%s [%s] %zu/%zu %s ETA %s\033[K", label_.c_str(), bar.c_str(), done, total_, figures.c_str(), eta.c_str());
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
  }

 private:
  std::string label_;
  size_t total_;
  bool tty_, drawn_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
};

}  // namespace nvs::cli
