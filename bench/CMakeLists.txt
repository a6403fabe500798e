add_executable(nvs-bench main.cpp bench.cpp engine_bench.cpp kernels_bench.cpp model_shapes.cpp data_bench.cpp train_bench.cpp)
target_link_libraries(nvs-bench PRIVATE nvs_model nvs_data nvs_kernels CLI11::CLI11 nlohmann_json::nlohmann_json nvs_warnings)
# train_step runs bench/torch_train_step.py from the source tree as its PyTorch reference.
target_compile_definitions(nvs-bench PRIVATE NVS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
