# grainflow: the command-line client (depends on api/; on the solver only for the local `grainflow run`).
add_executable(grainflow main.cpp spec_commands.cpp run_command.cpp)
target_link_libraries(grainflow PRIVATE grainflow_api grainflow_run CLI11::CLI11 grainflow_options)
