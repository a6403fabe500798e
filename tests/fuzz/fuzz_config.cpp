// A configuration file given as --preset FILE (with its "base" preset and overrides), and what
// is derived from an accepted one.
#include "fuzz_input.hpp"
#include "trainer/model/config.hpp"

NVS_FUZZ_TARGET(config) {
  auto file = nvs::fuzz::write_file("config.json", data, size);
  nvs::fuzz::value_or_error([&] {
    nvs::model::ModelConfig c = nvs::model::preset(file.string());
    nvs::model::trunk_sizes(c);
    nvs::model::estimate_flops(c);
  });
}
