# grainflow: the command-line client (depends on api/; on the solver only for the local `grainflow run`).
# grainflow_client holds the daemon client (HTTP, commands, completion) so the unit tests can link it.
add_library(grainflow_client STATIC http_client.cpp daemon_commands.cpp completion.cpp spec_commands.cpp)
target_include_directories(grainflow_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grainflow_client PUBLIC grainflow_api CLI11::CLI11 Boost::headers Threads::Threads
                      PRIVATE grainflow_options)
add_executable(grainflow main.cpp run_command.cpp)
target_link_libraries(grainflow PRIVATE grainflow_client grainflow_api grainflow_run CLI11::CLI11 grainflow_options)
# Built with MPI, `grainflow run` started by mpirun or srun runs on those ranks (solver/run/mpi).
if(GRAINFLOW_MPI)
  target_link_libraries(grainflow PRIVATE grainflow_run_mpi)
  target_compile_definitions(grainflow PRIVATE GRAINFLOW_WITH_MPI)
endif()
