# libFuzzer targets, built only with GRAINFLOW_FUZZ=ON (configure preset "fuzz"; run them with
# tests/fuzz/run_fuzzers.sh). The top-level CMakeLists.txt then adds this directory instead of the rest of the
# tree: the targets link the api library and the server sources they exercise, not the solver, the job store
# or HDF5.
#   fuzz_spec    job-spec reader and validator (request bodies, --set overrides)
#   fuzz_router  route table (real spec and static routes, stubs at the job routes' patterns), query decoding
#   fuzz_http    HTTP/1.1 request reader with the daemon's limits
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GRAINFLOW_FUZZ needs clang's libFuzzer: configure with `cmake --preset fuzz`")
endif()

# Every object gets libFuzzer's coverage instrumentation, ASan and UBSan (any UB report aborts); only the
# fuzz executables link libFuzzer itself (its main()).
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer)
add_link_options(-fsanitize=address,undefined)

add_subdirectory(${PROJECT_SOURCE_DIR}/api ${CMAKE_BINARY_DIR}/api)

set(server_dir ${PROJECT_SOURCE_DIR}/server)
add_library(grainflow_fuzz_server STATIC
  ${server_dir}/http/message.cpp
  ${server_dir}/http/router.cpp
  ${server_dir}/http/stream.cpp
  ${server_dir}/http/request_reader.cpp
  ${server_dir}/routes/spec_routes.cpp
  ${server_dir}/routes/static_routes.cpp)
target_include_directories(grainflow_fuzz_server PUBLIC ${server_dir})
target_link_libraries(grainflow_fuzz_server PUBLIC grainflow_api Boost::headers Threads::Threads
                      PRIVATE grainflow_options)

function(grainflow_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE grainflow_fuzz_server grainflow_options)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

grainflow_add_fuzzer(fuzz_spec fuzz_spec.cpp)
grainflow_add_fuzzer(fuzz_router fuzz_router.cpp)
# A dashboard of three small files, so that the static routes serve something.
target_compile_definitions(fuzz_router PRIVATE GRAINFLOW_FUZZ_DASHBOARD_DIR="${CMAKE_CURRENT_SOURCE_DIR}/dashboard")
grainflow_add_fuzzer(fuzz_http fuzz_http.cpp)

add_custom_target(fuzzers DEPENDS fuzz_spec fuzz_router fuzz_http)
