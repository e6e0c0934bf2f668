grainflow_add_gtest(NAME test_server_routes LABEL unit
  SOURCES test_router.cpp test_service_api.cpp test_config.cpp test_job_store.cpp test_static_routes.cpp
  test_job_events.cpp test_result_routes.cpp test_query_decoding.cpp
  test_job_events_resume.cpp test_snapshot_binary.cpp test_request_reader.cpp LIBS grainflow_server)
grainflow_add_gtest(NAME test_daemon_http LABEL integration SERVICE SOURCES test_daemon_http.cpp LIBS grainflow_server)
target_compile_definitions(test_daemon_http PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>")
add_dependencies(test_daemon_http grainflowd)
grainflow_add_gtest(NAME test_daemon_jobs LABEL integration SERVICE TIMEOUT 900 SOURCES test_daemon_jobs.cpp
                    LIBS grainflow_server grainflow_run)
target_compile_definitions(test_daemon_jobs PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_daemon_jobs grainflowd)
grainflow_add_gtest(NAME test_daemon_events LABEL integration SERVICE TIMEOUT 900 SOURCES test_daemon_events.cpp
                    LIBS grainflow_server grainflow_run)
target_compile_definitions(test_daemon_events PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_daemon_events grainflowd)
grainflow_add_gtest(NAME test_daemon_event_resume LABEL integration SERVICE TIMEOUT 600
                    SOURCES test_daemon_event_resume.cpp LIBS grainflow_server)
target_compile_definitions(test_daemon_event_resume PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_daemon_event_resume grainflowd)
grainflow_add_gtest(NAME test_daemon_hostile_input LABEL integration SERVICE SOURCES test_daemon_hostile_input.cpp
                    LIBS grainflow_server)
target_compile_definitions(test_daemon_hostile_input PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>")
add_dependencies(test_daemon_hostile_input grainflowd)
grainflow_add_gtest(NAME test_daemon_faults LABEL integration SERVICE TIMEOUT 900 SOURCES test_daemon_faults.cpp
                    LIBS grainflow_server)
target_compile_definitions(test_daemon_faults PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_daemon_faults grainflowd)
# A job on two MPI ranks through the local executor (mpirun) and the --max-ranks limit (release only, label
# mpi: tests/server/test_daemon_ranks.cpp says why).
if(GRAINFLOW_MPI)
  grainflow_add_gtest(NAME test_daemon_ranks LABEL mpi TIMEOUT 600 SOURCES test_daemon_ranks.cpp
                      LIBS grainflow_server)
  target_compile_definitions(test_daemon_ranks PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                             GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
  add_dependencies(test_daemon_ranks grainflowd grainflow)
endif()
