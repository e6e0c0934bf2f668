grainflow_add_gtest(NAME test_collapse_diagnostics LABEL unit
                    SOURCES test_diagnostics.cpp test_exact_sum.cpp test_front.cpp test_grain_series.cpp
                    LIBS grainflow_solver)
