// nvs-fuzz-replay [-v] TARGET FILE|DIR...: runs fuzz target TARGET (tests/fuzz/fuzz_TARGET.cpp) once
// on each file, as libFuzzer would, without libFuzzer: the ordinary and the sanitizer test
// suites replay each target's committed corpus (seeds, and every input a fuzz run found to
// crash) with it; -v prints what each input gave (accepted, or the refusal). Exit 1 naming the input when a target throws anything but the reader's
// nvs::Error refusal; a crash or a sanitizer report aborts the process.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "fuzz_input.hpp"

namespace nvs::fuzz {

static std::map<std::string, Target>& targets() {
  static std::map<std::string, Target> t;
  return t;
}

bool register_target(const char* name, Target target) {
  targets()[name] = target;
  return true;
}

}  // namespace nvs::fuzz

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  auto& targets = nvs::fuzz::targets();
  const bool verbose = argc > 1 && std::string(argv[1]) == "-v";
  if (verbose) --argc, ++argv;
  auto it = argc >= 3 ? targets.find(argv[1]) : targets.end();
  if (it == targets.end()) {
    std::fprintf(stderr, "usage: nvs-fuzz-replay [-v] TARGET FILE|DIR...; targets:");
    for (const auto& [name, target] : targets) std::fprintf(stderr, " %s", name.c_str());
    std::fprintf(stderr, "\n");
    return 2;
  }
  std::vector<fs::path> inputs;
  for (int i = 2; i < argc; ++i) {
    if (fs::is_directory(argv[i])) {
      for (const auto& e : fs::directory_iterator(argv[i])) inputs.push_back(e.path());
    } else {
      inputs.push_back(argv[i]);
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "nvs-fuzz-replay: no inputs\n");
    return 2;
  }
  for (const fs::path& input : inputs) {
    std::ifstream in(input, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) {
      std::fprintf(stderr, "nvs-fuzz-replay: %s: cannot read\n", input.c_str());
      return 1;
    }
    try {
      nvs::fuzz::refusals().clear();
      it->second(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
      if (verbose) std::printf("%s: %s\n", input.filename().c_str(), nvs::fuzz::refusals().empty() ? "accepted" : nvs::fuzz::refusals().c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "FAIL: %s on %s: %s\n", argv[1], input.c_str(), e.what());
      return 1;
    }
  }
  std::printf("%s: %zu inputs replayed\n", argv[1], inputs.size());
  return 0;
}
