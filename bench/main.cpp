// nvs-bench: kernel, data and training-step benchmarks, medians with a same-run CPU reference.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>

#include "bench.hpp"

int main(int argc, char** argv) {
  CLI::App app{"nvs-bench: medians of nvs kernels on a Vulkan device, beside CPU references"};
  std::string json_path, filter = ".*", shape = ".*", device;
  int runs = 7;
  app.add_option("--json", json_path, "Write the results as JSON to this file");
  app.add_option("--filter", filter, "Run only benchmarks whose 'name:pass' matches this regex");
  app.add_option("--shape", shape, "Of the kernel benchmarks, time only the shapes whose text (as printed) matches this regex");
  app.add_option("--runs", runs, "Timed runs per benchmark (after one warm-up)")->check(CLI::Range(1, 1000));
  app.add_option("--device", device, "Device: index or part of its name");
  try {
    app.parse(argc, argv);
    nvs::bench::Options opts;
    opts.runs = runs;
    opts.filter = std::regex(filter);
    opts.shape = std::regex(shape);
    nvs::ContextOptions copts;
    copts.device = device;
    nvs::Context ctx(copts);
    std::printf("device: %s (%s, %s)\n", ctx.profile().name.c_str(), nvs::device_type_name(ctx.profile().type),
                ctx.profile().driver.c_str());
    nvs::bench::Suite suite(ctx, opts);
    nvs::bench::engine_benchmarks(suite);
    nvs::bench::kernel_benchmarks(suite);
    nvs::bench::data_benchmarks(suite);
    nvs::bench::train_benchmarks(suite);
    suite.print_targets();
    if (!json_path.empty()) {
      std::ofstream out(json_path);
      out << suite.json().dump(2) << "\n";
      if (!out) throw std::runtime_error("cannot write " + json_path);
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::regex_error& e) {
    std::fprintf(stderr, "nvs-bench: error: --filter or --shape is not a valid regex: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nvs-bench: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
