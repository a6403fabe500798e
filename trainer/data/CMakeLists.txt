# 3D-NVS data: procedural shapes, mesh files, voxels, the view sphere, the renderer's host side,
# datasets and training batches.
add_library(nvs_data STATIC
  image.cpp image_text.cpp mesh.cpp views.cpp
  shapes.cpp shape_builder.cpp shape_parts.cpp shape_textures.cpp shape_seating.cpp shape_furniture.cpp shape_vehicles.cpp shape_watercraft.cpp shape_devices.cpp  # shapes
  file_io.cpp obj_read.cpp obj_write.cpp off_read.cpp stl_read.cpp mesh_io.cpp voxelize.cpp binvox.cpp voxel_grid.cpp  # mesh files and voxels
  dataset.cpp json_file.cpp r2n2.cpp pix3d.cpp pix3d_views.cpp mat_file.cpp voxel_files.cpp  # datasets
  augment.cpp batches.cpp  # batches
  renderer.cpp render_reference.cpp store_writer.cpp device_batches.cpp  # renderer, store writer, device batches
)
target_include_directories(nvs_data PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nvs_data PUBLIC nvs_engine glm::glm PRIVATE nvs_shaders ${OpenCV_LIBS} nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader Threads::Threads nvs_warnings)
target_include_directories(nvs_data SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(nvs_data PRIVATE ZLIB::ZLIB)
