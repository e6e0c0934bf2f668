# Whole tiny runs through the job runner: real packing, real collapse, real HDF5 files.
grainflow_add_gtest(NAME test_job_runner LABEL integration TIMEOUT 900 SOURCES test_job_runner.cpp
                    LIBS grainflow_run)
target_compile_definitions(test_job_runner PRIVATE GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
