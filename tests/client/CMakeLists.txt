# The CLI binary, run as a real process.
grainflow_add_gtest(NAME test_cli_spec LABEL integration SOURCES test_spec_commands.cpp LIBS grainflow_api)
target_compile_definitions(test_cli_spec PRIVATE GRAINFLOW_CLI="$<TARGET_FILE:grainflow>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_cli_spec grainflow)
