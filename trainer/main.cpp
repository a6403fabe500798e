// nvs: the 3D-NVS command line. Every failure is one line on stderr and a non-zero exit.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "commands/commands.hpp"
#include "engine/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"nvs: next-view selection and multi-view voxel reconstruction (3D-NVS) on Vulkan"};
  app.require_subcommand(1);
  nvs::cli::Common common;
  nvs::cli::add_devices(app, common);
  nvs::cli::add_selftest(app, common);
  nvs::cli::add_data(app, common);
  nvs::cli::add_train(app, common);
  nvs::cli::add_select(app, common);
  nvs::cli::add_reconstruct(app, common);
  nvs::cli::add_eval(app, common);
  nvs::cli::add_demo(app, common);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nvs: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
