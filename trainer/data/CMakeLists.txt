# 3D-NVS data: procedural shapes, mesh files, voxels, the view sphere, the renderer's host side,
# datasets and training batches.
add_library(nvs_data STATIC
  image.cpp mesh.cpp views.cpp
  # shapes
  # mesh files and voxels
  # datasets
  # batches
  renderer.cpp render_reference.cpp  # renderer
)
target_include_directories(nvs_data PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nvs_data PUBLIC nvs_engine glm::glm PRIVATE nvs_shaders ${OpenCV_LIBS} nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader Threads::Threads nvs_warnings)
target_include_directories(nvs_data SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
