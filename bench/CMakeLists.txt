add_executable(nvs-bench main.cpp bench.cpp engine_bench.cpp kernels_bench.cpp data_bench.cpp train_bench.cpp)
target_link_libraries(nvs-bench PRIVATE nvs_model nvs_data nvs_kernels CLI11::CLI11 nlohmann_json::nlohmann_json nvs_warnings)
