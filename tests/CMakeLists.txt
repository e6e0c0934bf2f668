# Tests mirror the source tree. Labels: unit, verification, integration, slow.
include(GoogleTest)

# grainflow_add_gtest(NAME <exe> LABEL <label> [SERVICE] SOURCES ... LIBS ... [ENVIRONMENT VAR=value ...])
# Builds one GoogleTest executable and registers each of its tests with CTest under the given label.
# SERVICE marks the daemon's tests (their suites are named Daemon*), which the sanitizer builds run as well:
# target `service-tests`, test presets debug-asan-service and debug-tsan.
function(grainflow_add_gtest)
  cmake_parse_arguments(ARG "SERVICE" "NAME;LABEL;TIMEOUT" "SOURCES;LIBS;ENVIRONMENT" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} grainflow_options GTest::gtest_main)
  target_compile_definitions(${ARG_NAME} PRIVATE GRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The sanitizer builds compile the test sources themselves without optimisation: the code under test is in
  # the libraries (built at the preset's -O1), and the largest test files (Boost.Beast, GoogleTest) compile
  # in 23 s at -O0 against 39 s at -O1 (with ASan, UBSan and -g1).
  if(GRAINFLOW_SANITIZE OR GRAINFLOW_TSAN)
    target_compile_options(${ARG_NAME} PRIVATE -O0)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  if(ARG_SERVICE)
    set_property(GLOBAL APPEND PROPERTY GRAINFLOW_TESTS_service ${ARG_NAME})
  endif()
  set(env_property "")
  if(ARG_ENVIRONMENT)
    set(env_property ENVIRONMENT "${ARG_ENVIRONMENT}")
  endif()
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT} ${env_property})
  set_property(GLOBAL APPEND PROPERTY GRAINFLOW_TESTS_${ARG_LABEL} ${ARG_NAME})
endfunction()

add_subdirectory(api)
add_subdirectory(solver)
add_subdirectory(client)
add_subdirectory(server)
add_subdirectory(deploy)
add_subdirectory(dashboard)

# `unit-tests`: only the executables of the `unit` label (and what they run), so that the sanitizer build of
# deploy/test.sh compiles what its `ctest --preset debug-asan` runs, not the whole tree.
get_property(grainflow_unit_tests GLOBAL PROPERTY GRAINFLOW_TESTS_unit)
add_custom_target(unit-tests DEPENDS ${grainflow_unit_tests})

# `service-tests`: the daemon's test executables (SERVICE) and the daemon, for the sanitizer builds of
# deploy/test.sh.
get_property(grainflow_service_tests GLOBAL PROPERTY GRAINFLOW_TESTS_service)
add_custom_target(service-tests DEPENDS ${grainflow_service_tests} grainflowd)
