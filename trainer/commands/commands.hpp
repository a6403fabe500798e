#pragma once
// The subcommands of `nvs`; each registers its options on the CLI11 app and runs when chosen.
#include <CLI/CLI.hpp>

#include <string>

namespace nvs::cli {

// Options every command shares.
struct Common {
  std::string device;  // --device N|NAME
};

void add_devices(CLI::App& app, Common& common);
void add_selftest(CLI::App& app, Common& common);
void add_data(CLI::App& app, Common& common);  // data make, render, voxelize
void add_train(CLI::App& app, Common& common);
void add_select(CLI::App& app, Common& common);       // nvs select: the next view from an image
void add_reconstruct(CLI::App& app, Common& common);  // nvs reconstruct: voxels from two views
void add_eval(CLI::App& app, Common& common);         // nvs eval: the paper's experiments on a split
void add_demo(CLI::App& app, Common& common);         // nvs demo: data, training and evaluation in one command

}  // namespace nvs::cli
