# Debian 12 packages only (scripts/setup.sh installs them).
find_package(Vulkan REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
