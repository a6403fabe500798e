# 3D-NVS evaluation: the model over a split (evaluate), the selectors, intervals and summary
# (summary), sequential selection (sequential), the report and its figures; behind `nvs eval`.
add_library(nvs_eval STATIC evaluate.cpp summary.cpp sequential.cpp report.cpp figures.cpp)
target_include_directories(nvs_eval PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(nvs_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(nvs_eval PUBLIC nvs_train PRIVATE ${OpenCV_LIBS} nvs_warnings)
