# grainflowd: the job service. grainflow_server holds everything but main() so tests can link it.
add_library(grainflow_server STATIC
  config.cpp
  metrics.cpp
  service_api.cpp
  http/message.cpp
  http/router.cpp
  http/request_reader.cpp
  http/server.cpp
  http/stream.cpp
  routes/spec_routes.cpp
  routes/idempotency.cpp
  routes/job_routes.cpp
  routes/sweep_routes.cpp
  routes/event_routes.cpp
  routes/result_routes.cpp
  routes/static_routes.cpp
  jobs/data_layout.cpp
  jobs/disk_space.cpp
  jobs/worker_pool.cpp
  jobs/job_events.cpp
  jobs/slurm_executor.cpp
  jobs/rank_job.cpp
  store/job_store.cpp)
target_include_directories(grainflow_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grainflow_server PUBLIC grainflow_api grainflow_run Boost::headers CLI11::CLI11 Threads::Threads SQLite::SQLite3
                      PRIVATE grainflow_options)
# The result routes read snapshot attributes and shapes straight from the HDF5 file.
target_include_directories(grainflow_server PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(grainflow_server PRIVATE ${HDF5_C_LIBRARIES})
# Default --dashboard-dir: where dashboard/CMakeLists.txt puts the built app.
set_property(SOURCE config.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             GRAINFLOW_DASHBOARD_DIR="${CMAKE_BINARY_DIR}/dashboard")
add_executable(grainflowd main.cpp)
target_link_libraries(grainflowd PRIVATE grainflow_server grainflow_options)
