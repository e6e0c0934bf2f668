# HDF5 result files. HDF5's C library is private to the solver: its headers do not leak into users.
target_sources(grainflow_solver PRIVATE result_file.cpp)
target_include_directories(grainflow_solver PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(grainflow_solver PRIVATE ${HDF5_C_LIBRARIES})
