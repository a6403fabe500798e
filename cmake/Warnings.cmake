# One place for the warning flags every target of the project builds with (clang, for the fuzz
# build, lacks GCC's -Wshadow=local).
add_library(nvs_warnings INTERFACE)
target_compile_options(nvs_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local> -Wno-missing-field-initializers)
