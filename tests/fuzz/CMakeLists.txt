# One fuzz target per reader of outside input (fuzz_<name>.cpp, corpus/<name>/).
# - NVS_FUZZ=ON (clang; scripts/reliability.sh): fuzz/fuzz_<name>, libFuzzer binaries. The
#   whole project is compiled with libFuzzer's coverage instrumentation plus AddressSanitizer
#   and UndefinedBehaviorSanitizer (cmake/Sanitizers.cmake), so coverage reaches into the
#   readers and any memory error or undefined behaviour is a finding.
# - Otherwise, with the tests: nvs-fuzz-replay, every target in one binary, and a test per
#   target replaying its committed corpus.
set(NVS_FUZZ_TARGETS binvox mat obj off stl safetensors png config index pix3d r2n2)
set(NVS_FUZZ_LIBS nvs_model nvs_data nvs_engine nlohmann_json::nlohmann_json nvs_warnings)
if(NVS_FUZZ)
  add_custom_target(fuzz_all)
  foreach(t IN LISTS NVS_FUZZ_TARGETS)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ${NVS_FUZZ_LIBS})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(fuzz_all fuzz_${t})
  endforeach()
else()
  list(TRANSFORM NVS_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE sources)
  list(TRANSFORM sources APPEND .cpp)
  add_executable(nvs-fuzz-replay replay_main.cpp ${sources})
  target_compile_definitions(nvs-fuzz-replay PRIVATE NVS_FUZZ_REPLAY)
  target_link_libraries(nvs-fuzz-replay PRIVATE ${NVS_FUZZ_LIBS})
  foreach(t IN LISTS NVS_FUZZ_TARGETS)
    add_test(NAME fuzz_corpus.${t} COMMAND nvs-fuzz-replay ${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  endforeach()
endif()
