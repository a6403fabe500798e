#pragma once
// What every fuzz target shares. Each hands libFuzzer's bytes to a reader the way a user's file
// reaches it, as a file on disk (in a private scratch directory, on tmpfs where there is one),
// so the whole path from open() to the parsed value is under test. A reader's answer to bad
// input is an nvs::Error with a one-line message naming the file; any other exception escaping,
// a crash, a sanitizer report, a hang or a huge allocation is a finding.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include "engine/error.hpp"

namespace nvs::fuzz {

// This process's scratch directory, made on first use and removed at exit.
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    std::string base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path().string();
    std::string tmpl = base + "/nvs-fuzz-XXXXXX";
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("fuzz: cannot make a scratch directory in " + base);
    std::atexit([] { std::error_code ec; std::filesystem::remove_all(scratch(), ec); });
    return std::filesystem::path(tmpl);
  }();
  return dir;
}

// Writes `bytes` to scratch()/name (directories made as needed) and returns the path.
inline std::filesystem::path write_file(const std::string& name, const void* bytes, size_t size) {
  std::filesystem::path p = scratch() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(bytes), std::streamsize(size));
  if (!out) throw std::runtime_error("fuzz: cannot write " + p.string());
  return p;
}
inline std::filesystem::path write_file(const std::string& name, const std::string& text) {
  return write_file(name, text.data(), text.size());
}

// The refusals of the current input, "" when every reader accepted it (nvs-fuzz-replay -v).
inline std::string& refusals() {
  static std::string r;
  return r;
}

// Runs the reader; nvs::Error is its expected refusal and must be one line naming a file of the
// input (the one written, or one it led to, all under scratch()).
template <class Read>
void value_or_error(Read read) {
  try {
    read();
  } catch (const Error& e) {
    std::string message = e.what();
    refusals() += (refusals().empty() ? "" : "; ") + message;
    if (message.find(scratch().string()) == std::string::npos || message.find('\n') != std::string::npos) {
      throw std::logic_error("fuzz: an error that is not one line naming the input's file: " + message);
    }
  }
}

// NVS_FUZZ_TARGET(name) { body using data and size }: under libFuzzer (NVS_FUZZ) the binary's
// LLVMFuzzerTestOneInput; otherwise one entry of nvs-fuzz-replay, which runs every target over
// its committed corpus in the ordinary test suite (replay_main.cpp), so an input that once
// crashed a reader stays a regression test on every build.
using Target = void (*)(const uint8_t* data, size_t size);
#ifdef NVS_FUZZ_REPLAY
bool register_target(const char* name, Target target);
#define NVS_FUZZ_TARGET(name)                                                               \
  static void fuzz_##name(const uint8_t* data, size_t size);                                \
  [[maybe_unused]] static const bool registered_##name = nvs::fuzz::register_target(#name, fuzz_##name); \
  static void fuzz_##name(const uint8_t* data, size_t size)
#else
#define NVS_FUZZ_TARGET(name)                                                               \
  static void fuzz_##name(const uint8_t* data, size_t size);                                \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {                 \
    fuzz_##name(data, size);                                                                \
    return 0;                                                                               \
  }                                                                                         \
  static void fuzz_##name(const uint8_t* data, size_t size)
#endif

}  // namespace nvs::fuzz
