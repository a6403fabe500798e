# The C++ face of each kernel (shape checks, variant choice, dispatch) and its CPU reference.
add_library(nvs_kernels STATIC
  dispatch.cpp elementwise.cpp reduce.cpp gemm.cpp conv.cpp linear.cpp activation.cpp batchnorm.cpp pool.cpp softmax.cpp
  loss.cpp optimizer.cpp random.cpp reference.cpp reference_conv.cpp reference_ops.cpp)
target_include_directories(nvs_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(nvs_kernels PUBLIC nvs_engine Eigen3::Eigen PRIVATE nvs_shaders OpenMP::OpenMP_CXX nvs_warnings)

# The CPU references are also nvs-bench's same-run baseline: build them for this machine's
# vector units, or the baseline would be an SSE2 Eigen and every ratio flattering. Turn off to
# build binaries for another x86-64 machine.
option(NVS_NATIVE_REFERENCE "Compile the CPU references with -march=native" ON)
if(NVS_NATIVE_REFERENCE)
  set_source_files_properties(reference.cpp reference_conv.cpp PROPERTIES COMPILE_OPTIONS "-march=native;-Wno-maybe-uninitialized")
  # (GCC 12 warns falsely inside its own AVX-512 intrinsics as Eigen inlines them.)
endif()
