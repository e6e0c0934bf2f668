# grainflowd: the job service. grainflow_server holds everything but main() so tests can link it.
add_library(grainflow_server STATIC
  config.cpp
  metrics.cpp
  service_api.cpp
  http/message.cpp
  http/router.cpp
  http/server.cpp
  routes/spec_routes.cpp
  routes/job_routes.cpp
  routes/sweep_routes.cpp
  jobs/data_layout.cpp
  jobs/worker_pool.cpp
  store/job_store.cpp)
target_include_directories(grainflow_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grainflow_server PUBLIC grainflow_api grainflow_run Boost::headers CLI11::CLI11 Threads::Threads SQLite::SQLite3
                      PRIVATE grainflow_options)
add_executable(grainflowd main.cpp)
target_link_libraries(grainflowd PRIVATE grainflow_server grainflow_options)
