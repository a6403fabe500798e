# One place for the warning flags every target of the project builds with.
add_library(nvs_warnings INTERFACE)
target_compile_options(nvs_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local -Wno-missing-field-initializers)
