# The Vulkan runtime. Knows nothing of kernels or of 3D-NVS.
add_library(nvs_engine STATIC
  error.cpp device_profile.cpp instance.cpp context.cpp memory.cpp tensor.cpp pipeline.cpp
  recorder.cpp profiler.cpp safetensors.cpp raster.cpp)
target_include_directories(nvs_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(nvs_engine PUBLIC Vulkan::Vulkan Threads::Threads PRIVATE nvs_warnings nlohmann_json::nlohmann_json)
