# Whole tiny runs through the job runner: real packing, real collapse, real HDF5 files.
grainflow_add_gtest(NAME test_job_runner LABEL integration TIMEOUT 900 SOURCES test_job_runner.cpp
                    LIBS grainflow_run)
target_compile_definitions(test_job_runner PRIVATE GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
target_include_directories(test_job_runner PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
# Checkpoints: the file format and store (unit), and stop/resume against uninterrupted runs (verification).
grainflow_add_gtest(NAME test_checkpoint LABEL unit SOURCES test_checkpoint.cpp LIBS grainflow_run)
target_include_directories(test_checkpoint PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
grainflow_add_gtest(NAME test_run_resume LABEL verification TIMEOUT 900 SOURCES test_run_resume.cpp
                    LIBS grainflow_run)
target_compile_definitions(test_run_resume PRIVATE GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
target_include_directories(test_run_resume PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
# The settling preset (paper §4.2, CFD-DEM) through the job runner.
grainflow_add_gtest(NAME test_settling_run LABEL integration TIMEOUT 600 SOURCES test_settling_run.cpp
                    LIBS grainflow_run)
# A submerged collapse (S1 tiny, CFD-DEM) against the dry D1 of the same column.
grainflow_add_gtest(NAME test_submerged_run LABEL integration TIMEOUT 900 SOURCES test_submerged_run.cpp
                    LIBS grainflow_run)
target_compile_definitions(test_submerged_run PRIVATE GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
# The dam-break preset (Martin & Moyce 1952, no grains) through the job runner.
grainflow_add_gtest(NAME test_dam_break_run LABEL integration TIMEOUT 300 SOURCES test_dam_break_run.cpp
                    LIBS grainflow_run)
target_include_directories(test_dam_break_run PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
# The deposit rest criterion (T_stop) ending a tiny D1, and resumed inside its window.
grainflow_add_gtest(NAME test_rest_run LABEL integration TIMEOUT 300 SOURCES test_rest_run.cpp LIBS grainflow_run)
target_compile_definitions(test_rest_run PRIVATE GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
# The settling grain and the dam break stopped and resumed from their checkpoints (the one run loop).
grainflow_add_gtest(NAME test_scenario_resume LABEL verification TIMEOUT 600 SOURCES test_scenario_resume.cpp
                    LIBS grainflow_run)
target_include_directories(test_scenario_resume PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
# The spec's enumerations against the solver's model registries (contact laws, drag laws).
grainflow_add_gtest(NAME test_model_registries LABEL unit SOURCES test_model_registries.cpp LIBS grainflow_run)
target_include_directories(test_model_registries PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
# Packing to a requested column.phi0 (tiny D1 at 0.56 and 0.60) through the job runner, and its cache key:
# half the tiny column in CI, the whole one in the `slow` build. The packing runs on 2 threads: passive waiting
# keeps it fast while ctest runs another test on the other core (spinning threads lose their time slice at
# every barrier: over 300 s instead of under a minute).
grainflow_add_gtest(NAME test_packing_target LABEL integration TIMEOUT 300 SOURCES test_packing_target.cpp
                    LIBS grainflow_run ENVIRONMENT OMP_WAIT_POLICY=passive)
target_include_directories(test_packing_target PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
grainflow_add_gtest(NAME test_packing_target_slow LABEL slow TIMEOUT 600 SOURCES test_packing_target.cpp
                    LIBS grainflow_run)
target_include_directories(test_packing_target_slow PRIVATE ${PROJECT_SOURCE_DIR}/solver/run)
target_compile_definitions(test_packing_target_slow PRIVATE GRAINFLOW_PACKING_TARGET_SLOW=1)
# Loose against dense submerged columns with the viscosity scaled to the grain size: the pore pressures' signs
# and the loose column ahead (in CI).
grainflow_add_gtest(NAME test_loose_dense_viscous LABEL integration TIMEOUT 600 SOURCES test_loose_dense_viscous.cpp
                    LIBS grainflow_run)
target_compile_definitions(test_loose_dense_viscous PRIVATE
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
# Loose against dense submerged columns (tiny S1-loose and S1-dense): dilation and mobilised fraction.
grainflow_add_gtest(NAME test_loose_dense_run LABEL slow TIMEOUT 900 SOURCES test_loose_dense_run.cpp
                    LIBS grainflow_run)
target_compile_definitions(test_loose_dense_run PRIVATE GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
