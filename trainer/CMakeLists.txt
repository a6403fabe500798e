# 3D-NVS: data, and the command line (and, as they land, model, train and eval).
add_subdirectory(data)
add_subdirectory(model)
add_subdirectory(train)
add_subdirectory(eval)
add_executable(nvs main.cpp commands/devices.cpp commands/selftest.cpp commands/data.cpp commands/train.cpp commands/infer.cpp commands/eval.cpp commands/demo.cpp)
target_link_libraries(nvs PRIVATE nvs_eval nvs_train nvs_data nvs_kernels CLI11::CLI11 nlohmann_json::nlohmann_json nvs_warnings)
