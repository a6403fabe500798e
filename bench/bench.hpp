#pragma once
// nvs-bench's harness: medians of repeated timings, results in the JSON schema of README.md.
#include <nlohmann/json.hpp>

#include <chrono>
#include <functional>
#include <initializer_list>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "engine/context.hpp"

namespace nvs::bench {

struct Reference {
  std::string name;
  double median_ms;
};

// The floor an issue sets on a result's rate on lavapipe (the training kernels' GFLOP/s and
// GB/s, the renderer's views/s): checked only there, printed beside the figure and kept in the
// JSON, so that one run says which targets a sitting met. Never a reason to fail: a benchmark
// reports, and a slow sitting of a shared machine is not a regression.
struct Target {
  std::string unit;  // "gflops", "gbps" or a key of Result::extra ("views_per_s")
  double min = 0;
};

struct Result {
  std::string name, pass, shape;
  double median_ms = 0;
  int runs = 0;
  std::optional<double> gflops, gbps;
  std::optional<Reference> reference;
  nlohmann::json extra = nlohmann::json::object();  // further figures a benchmark reports
  std::optional<Target> target;
  double rate(const std::string& unit) const;  // gflops, gbps or extra[unit]; 0 if absent
};

struct Options {
  int runs = 7;
  std::regex filter{".*"};
  std::regex shape{".*"};  // of the shape text a result prints
};

// Median milliseconds of `runs` calls of `fn` after one warm-up call.
double median_ms(int runs, const std::function<void()>& fn);

class Suite {
 public:
  Suite(Context& ctx, Options opts) : ctx_(ctx), opts_(std::move(opts)) {}
  Context& context() { return ctx_; }
  const Options& options() const { return opts_; }
  bool wanted(const std::string& name, const std::string& pass) const;
  bool wanted(const std::string& name, std::initializer_list<const char*> passes) const;  // any of them
  bool shape_wanted(const std::string& shape) const;
  void add(Result r);  // prints a line and keeps the result
  // Whether the issues' targets apply here: they are set for lavapipe, so elsewhere add() drops
  // a result's target.
  bool targets_apply() const;
  // After the run: how many targeted results met their floor, which did not, and the closest.
  void print_targets() const;
  // A benchmark the device cannot run (a buffer over its limits, say): printed and listed in
  // the JSON's "skipped" with the reason, and the suite goes on.
  void skip(const std::string& name, const std::string& pass, const std::string& shape, const std::string& reason);
  nlohmann::json json() const;

 private:
  struct Tally {
    int rows = 0, met = 0;
    const Result* closest = nullptr;  // the smallest rate / target
  };
  Tally tally() const;  // of the results with a target (none where targets do not apply)

  Context& ctx_;
  Options opts_;
  std::vector<Result> results_;
  nlohmann::json skipped_ = nlohmann::json::array();
};

// Each file of benchmarks registers one function.
void engine_benchmarks(Suite& s);
void kernel_benchmarks(Suite& s);
void data_benchmarks(Suite& s);
void train_benchmarks(Suite& s);

}  // namespace nvs::bench
