grainflow_add_gtest(NAME test_result_file LABEL unit SOURCES test_result_file.cpp LIBS grainflow_solver)
