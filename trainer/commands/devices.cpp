// `nvs devices [--json]`: every Vulkan device with its profile, and which one would be chosen.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "engine/context.hpp"
#include "engine/instance.hpp"

namespace nvs::cli {

static nlohmann::json to_json(const DeviceProfile& p, bool selected) {
  return {{"index", p.index},
          {"name", p.name},
          {"type", device_type_name(p.type)},
          {"driver", p.driver},
          {"api_version", api_version_string(p.api_version)},
          {"subgroup_size", p.subgroup_size},
          {"subgroup_arithmetic", p.subgroup_arithmetic},
          {"max_storage_buffer_range", p.max_storage_buffer_range},
          {"max_texel_buffer_elements", p.max_texel_buffer_elements},
          {"max_allocation_size", p.max_allocation_size},
          {"max_shared_memory", p.max_shared_memory},
          {"timestamp_period_ns", p.timestamp_period},
          {"fp16", p.fp16},
          {"int8", p.int8},
          {"int64", p.int64},
          {"cooperative_matrix", p.cooperative_matrix},
          {"push_descriptors", p.push_descriptors},
          {"uma", p.uma},
          {"device_local_bytes", p.device_local_bytes},
          {"selected", selected}};
}

void add_devices(CLI::App& app, Common& common) {
  auto* cmd = app.add_subcommand("devices", "List Vulkan devices and the one nvs would use");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print a JSON list");
  cmd->add_option("--device", common.device, "Device to mark as chosen: index or part of its name (default: $NVS_DEVICE, then automatic)");
  cmd->callback([json, &common] {
    Instance instance;
    std::string choice = common.device;
    if (choice.empty())
      if (const char* e = std::getenv("NVS_DEVICE")) choice = e;
    const uint32_t chosen = choose_device(instance.profiles(), choice, Requirements{});
    if (*json) {
      nlohmann::json list = nlohmann::json::array();
      for (auto& p : instance.profiles()) list.push_back(to_json(p, p.index == chosen));
      std::cout << list.dump(2) << "\n";
      return;
    }
    for (auto& p : instance.profiles()) {
      std::printf("%s %u: %s (%s, %s)\n", p.index == chosen ? "*" : " ", p.index, p.name.c_str(), device_type_name(p.type),
                  p.driver.c_str());
      std::printf("    Vulkan %s, subgroup %u%s, storage buffer range %.0f MiB, texel elements %llu, shared memory %u KiB\n",
                  api_version_string(p.api_version).c_str(), p.subgroup_size, p.subgroup_arithmetic ? " (arithmetic)" : " (no arithmetic)",
                  double(p.max_storage_buffer_range) / (1 << 20),
                  static_cast<unsigned long long>(p.max_texel_buffer_elements), p.max_shared_memory / 1024);
      std::printf("    fp16 %s, int8 %s, int64 %s, cooperative matrix %s, push descriptors %s, %s memory %.1f GiB, timestamps %s\n",
                  p.fp16 ? "yes" : "no", p.int8 ? "yes" : "no", p.int64 ? "yes" : "no", p.cooperative_matrix ? "yes" : "no",
                  p.push_descriptors ? "yes" : "no", p.uma ? "unified" : "device-local",
                  double(p.device_local_bytes) / (1ull << 30), p.timestamps ? "yes" : "no");
    }
    std::printf("(* = the device nvs uses; choose another with --device N|NAME or NVS_DEVICE)\n");
  });
}

}  // namespace nvs::cli
