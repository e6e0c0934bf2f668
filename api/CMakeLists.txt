# grainflow_api: the job specification (one declaration per parameter), validation, presets, schema.
# It knows nothing of the solver's internals.
add_library(grainflow_api STATIC
  src/parameter_table.cpp
  src/spec_io.cpp
  src/validation.cpp
  src/estimate.cpp
  src/presets.cpp
  src/schema.cpp
  src/issues.cpp
  src/sha256.cpp
  src/json_input.cpp
  src/sweep_fit.cpp)
target_include_directories(grainflow_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grainflow_api PUBLIC nlohmann_json::nlohmann_json PRIVATE grainflow_options)
# grainflow_physical_constants: the header physical_constants.hpp alone, for the solver's core libraries
# (which use nothing else of the api).
add_library(grainflow_physical_constants INTERFACE)
target_include_directories(grainflow_physical_constants INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
