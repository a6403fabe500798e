find_package(Catch2 2 REQUIRED)
include(Catch)

add_executable(nvs-tests
  main.cpp
  engine_device_test.cpp engine_memory_test.cpp engine_tensor_test.cpp engine_recorder_test.cpp
  engine_pipeline_cache_test.cpp engine_safetensors_test.cpp
  kernels_elementwise_test.cpp kernels_gemm_test.cpp kernels_conv_test.cpp kernels_ops_test.cpp
  kernels_pytorch_test.cpp kernels_gradcheck_test.cpp
  data_shapes_test.cpp  # data: shapes
  data_mesh_io_test.cpp data_voxels_test.cpp  # data: mesh files and voxels
  data_dataset_test.cpp  # data: datasets
  data_batches_test.cpp  # data: batches
  data_render_test.cpp data_store_test.cpp data_silhouette_test.cpp data_device_batches_test.cpp  # data: views, renderer, store, device batches
  model_layers_test.cpp model_modules_test.cpp model_step_test.cpp model_whole_test.cpp  # model: layers, modules, training step, the whole model vs PyTorch
  model_config_test.cpp model_checkpoint_test.cpp model_pretrained_test.cpp  # model: config, checkpoints, a pretrained trunk
  eval_summary_test.cpp  # eval: selectors, intervals, summary
)
target_link_libraries(nvs-tests PRIVATE nvs_eval nvs_data nvs_model nvs_kernels Catch2::Catch2 nvs_warnings)
target_compile_definitions(nvs-tests PRIVATE NVS_REFERENCE_DIR="${CMAKE_SOURCE_DIR}/tests/reference")

# Every test runs on the chosen device (lavapipe here and in CI) with the Khronos validation
# layer on; any validation message fails the test. Pipeline caches go to the build tree.
# Mesa's own shader cache stays shared even where a test points XDG_CACHE_HOME elsewhere, so
# lavapipe compiles each shader once per build tree, not once per test.
# The sanitizer build points NVS_TEST_CACHE at the plain build's cache (scripts/reliability.sh):
# lavapipe's compiled shaders do not depend on how our code was built, and LLVM compiling them
# under ASan's allocator is ~6x slower, which would put the job past CI's time.
set(NVS_TEST_CACHE ${CMAKE_BINARY_DIR}/test-cache CACHE PATH "where the tests keep pipeline and shader caches")
file(MAKE_DIRECTORY ${NVS_TEST_CACHE}/mesa)  # Mesa does not create missing parents
set(NVS_TEST_ENV "NVS_VALIDATION=1;XDG_CACHE_HOME=${NVS_TEST_CACHE};MESA_SHADER_CACHE_DIR=${NVS_TEST_CACHE}/mesa")
# lavapipe compiles a shader on its first dispatch (the register-blocked GEMM takes ~15 s per
# variant); one selftest first fills the shared shader cache so the other tests do not each
# compile the same shaders again.
add_test(NAME warm_shader_cache COMMAND $<TARGET_FILE:nvs> selftest --size 64)
set_tests_properties(warm_shader_cache PROPERTIES FIXTURES_SETUP shader_cache ENVIRONMENT "${NVS_TEST_ENV}")
catch_discover_tests(nvs-tests TEST_SPEC "~[conv]" PROPERTIES ENVIRONMENT "${NVS_TEST_ENV}" FIXTURES_REQUIRED shader_cache)
# Everything on the convolution core runs in one process: its GEMM variants take 15-40 s each to
# compile on lavapipe, once per process that meets them first.
add_test(NAME kernels.conv COMMAND nvs-tests "[conv]" --durations yes)
set_tests_properties(kernels.conv PROPERTIES ENVIRONMENT "${NVS_TEST_ENV}" FIXTURES_REQUIRED shader_cache)

# The command line, as a user runs it.
set(CLI_CHECK ${CMAKE_CURRENT_SOURCE_DIR}/cli_check.sh)
add_test(NAME cli.devices_json COMMAND ${CLI_CHECK} 0 "\"selected\": true" $<TARGET_FILE:nvs> devices --json)
add_test(NAME cli.unknown_device COMMAND ${CLI_CHECK} 1 "^nvs: error: no Vulkan device matches 'no-such-gpu'" $<TARGET_FILE:nvs> devices --device no-such-gpu)
add_test(NAME cli.unknown_device_index COMMAND ${CLI_CHECK} 1 "^nvs: error: no Vulkan device matches '42'" $<TARGET_FILE:nvs> selftest --device 42)
add_test(NAME cli.unknown_flag COMMAND ${CLI_CHECK} 109 "--no-such-flag" $<TARGET_FILE:nvs> devices --no-such-flag)
add_test(NAME cli.tensor_over_limit COMMAND ${CLI_CHECK} 1 "^nvs: error: kernel '[a-z_0-9]+': binding [0-9] is [0-9.]+ MiB, over this device's maxStorageBufferRange of 128.0 MiB" $<TARGET_FILE:nvs> selftest --size 6000)
add_test(NAME cli.selftest_then_cache_hits COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_cache_hits.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.unwritable_cache_dir COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_unwritable_cache.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.data_make COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_data_make.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.train COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_train.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.infer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_infer.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.eval COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_eval.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.sync_validation COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_sync_validation.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.kill COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_kill.sh $<TARGET_FILE:nvs>)
add_test(NAME cli.resources COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_resources.sh $<TARGET_FILE:nvs>)
set_tests_properties(cli.resources PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(cli.devices_json cli.unknown_device cli.unknown_device_index cli.unknown_flag cli.tensor_over_limit
  cli.selftest_then_cache_hits cli.unwritable_cache_dir cli.data_make cli.train cli.infer cli.eval cli.sync_validation cli.kill cli.resources
  PROPERTIES ENVIRONMENT "${NVS_TEST_ENV};NVS_FIGURES=${CMAKE_BINARY_DIR}/figures" FIXTURES_REQUIRED shader_cache)
if(TARGET nvs-bench)  # not in the sanitizer build (scripts/reliability.sh)
  add_test(NAME bench.json COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_json.sh $<TARGET_FILE:nvs-bench>)
  set_tests_properties(bench.json PROPERTIES ENVIRONMENT "${NVS_TEST_ENV}" FIXTURES_REQUIRED shader_cache)
endif()
