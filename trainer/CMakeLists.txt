# 3D-NVS: the command line (and, as they land, data, model, train and eval).
add_executable(nvs main.cpp commands/devices.cpp commands/selftest.cpp)
target_link_libraries(nvs PRIVATE nvs_kernels CLI11::CLI11 nlohmann_json::nlohmann_json nvs_warnings)
