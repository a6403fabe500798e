// Our dataset store's index.json, as `nvs train --data DIR` opens it. The scratch store holds
// one complete object, chair/a1 (model.binvox, 11 views); the input is index.json, and where it
// holds a NUL byte, what follows the first one replaces chair/a1/views.json.
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_input.hpp"
#include "trainer/data/dataset.hpp"
#include "trainer/data/store_format.hpp"
#include "trainer/data/views.hpp"

static std::string valid_views_json() {
  nlohmann::json views = nlohmann::json::array();
  auto table = nvs::data::view_set(11);
  for (int i = 0; i < 11; ++i)
    views.push_back({{"index", i}, {"azimuth", table[size_t(i)].azimuth}, {"elevation", table[size_t(i)].elevation},
                     {"distance", 1.8}, {"fov", 60.0}, {"image", nvs::data::store::view_image_name(i)}});
  return nlohmann::json{{"views", views}}.dump();
}

NVS_FUZZ_TARGET(index) {
  static const std::string views = [] {
    for (int i = 0; i < 11; ++i) nvs::fuzz::write_file("store/chair/a1/" + nvs::data::store::view_image_name(i), "");
    nvs::fuzz::write_file("store/chair/a1/model.binvox", "");
    return valid_views_json();
  }();
  const char* bytes = reinterpret_cast<const char*>(data);
  const void* nul = std::memchr(bytes, 0, size);
  size_t index_size = nul ? size_t(static_cast<const char*>(nul) - bytes) : size;
  nvs::fuzz::write_file("store/index.json", bytes, index_size);
  if (nul) nvs::fuzz::write_file("store/chair/a1/views.json", bytes + index_size + 1, size - index_size - 1);
  else nvs::fuzz::write_file("store/chair/a1/views.json", views);
  nvs::fuzz::value_or_error([&] { nvs::data::Dataset::open(nvs::fuzz::scratch() / "store"); });
}
