grainflow_add_gtest(NAME test_collapse_diagnostics LABEL unit SOURCES test_diagnostics.cpp test_front.cpp
                    LIBS grainflow_solver)
