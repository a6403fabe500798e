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

struct Result {
  std::string name, pass, shape;
  double median_ms = 0;
  int runs = 0;
  std::optional<double> gflops, gbps;
  std::optional<Reference> reference;
  nlohmann::json extra = nlohmann::json::object();  // further figures a benchmark reports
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
  // A benchmark the device cannot run (a buffer over its limits, say): printed and listed in
  // the JSON's "skipped" with the reason, and the suite goes on.
  void skip(const std::string& name, const std::string& pass, const std::string& shape, const std::string& reason);
  nlohmann::json json() const;

 private:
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
