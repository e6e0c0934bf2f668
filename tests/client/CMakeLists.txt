# The CLI binary, run as a real process.
grainflow_add_gtest(NAME test_cli_spec LABEL integration SOURCES test_spec_commands.cpp LIBS grainflow_api)
target_compile_definitions(test_cli_spec PRIVATE GRAINFLOW_CLI="$<TARGET_FILE:grainflow>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_cli_spec grainflow)
# The daemon client's pure parts (URLs, event-stream parser, exit codes, formatting).
grainflow_add_gtest(NAME test_cli_client LABEL unit SOURCES test_http_client.cpp LIBS grainflow_client)
# The daemon client commands against a real grainflowd (and a scripted fake one for the event stream).
grainflow_add_gtest(NAME test_cli_daemon LABEL integration TIMEOUT 300 SOURCES test_daemon_commands.cpp
                    LIBS Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(test_cli_daemon PRIVATE GRAINFLOW_CLI="$<TARGET_FILE:grainflow>"
                           GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_cli_daemon grainflow grainflowd)
# `grainflow run --checkpoint-dir/--resume` as an executor calls it (SIGTERM, resume, identical datasets).
grainflow_add_gtest(NAME test_cli_run_checkpoint LABEL integration SOURCES test_run_checkpoint_flags.cpp
                    LIBS grainflow_solver)
target_compile_definitions(test_cli_run_checkpoint PRIVATE GRAINFLOW_CLI="$<TARGET_FILE:grainflow>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_cli_run_checkpoint grainflow)
# The Python package client/python (grainflow) against a real grainflowd with a token: a tiny D1 sweep end to
# end, list filters, field errors, cancel, fetch + open_result, the sweep-plot example; every JSON answer is
# checked against the response schemas of api/openapi.yaml (python3-jsonschema). Debian's python3 with
# python3-pytest, -numpy, -h5py, -matplotlib, -jsonschema, -yaml (deploy/install-deps.sh); a missing module
# fails the test with Python's message.
find_program(GRAINFLOW_PYTHON3 python3 HINTS /usr/bin)
add_test(NAME python.client
         COMMAND ${GRAINFLOW_PYTHON3} -m pytest ${CMAKE_CURRENT_SOURCE_DIR}/python -q -p no:cacheprovider
                 --grainflowd $<TARGET_FILE:grainflowd> --packing-cache ${CMAKE_BINARY_DIR}/test-packing-cache
                 --openapi ${PROJECT_SOURCE_DIR}/api/openapi.yaml)
set_tests_properties(python.client PROPERTIES LABELS integration TIMEOUT 600
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python:${CMAKE_CURRENT_SOURCE_DIR}/python;PYTHONDONTWRITEBYTECODE=1;MPLBACKEND=Agg")
