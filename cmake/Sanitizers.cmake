# NVS_SANITIZE=ON builds everything with AddressSanitizer and UndefinedBehaviorSanitizer (the
# reliability job's test suite, scripts/reliability.sh): any report aborts the process, so a
# finding fails its test rather than scrolling past.
option(NVS_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(NVS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined -Wl,--export-dynamic-symbol=dlclose)
  add_library(nvs_keep_modules OBJECT ${CMAKE_SOURCE_DIR}/tests/sanitizer/keep_modules.cpp)
  link_libraries(nvs_keep_modules)
endif()

# NVS_FUZZ=ON (clang only) adds libFuzzer's coverage instrumentation to everything and builds
# the fuzz targets of tests/fuzz/ (with the sanitizers above, which it turns on).
option(NVS_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(NVS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "NVS_FUZZ needs clang: cmake -DCMAKE_CXX_COMPILER=clang++ -DNVS_FUZZ=ON")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
