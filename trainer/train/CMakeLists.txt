# 3D-NVS training: the loop behind `nvs train` (run directory, checkpoints, resume, metrics)
# and validation during it.
add_library(nvs_train STATIC trainer.cpp validation.cpp metrics_log.cpp)
target_include_directories(nvs_train PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nvs_train PUBLIC nvs_model nvs_data PRIVATE nvs_warnings)
