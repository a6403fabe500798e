# 3D-NVS model: layers as modules on the kernels (forward/backward pairs, PyTorch-named
# parameters, preallocated state).
add_library(nvs_model STATIC
  layer.cpp init.cpp conv.cpp batchnorm.cpp linear.cpp pool.cpp activation.cpp sequential.cpp  # layers
)
target_include_directories(nvs_model PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nvs_model PUBLIC nvs_kernels PRIVATE nvs_warnings)
