target_sources(grainflow_solver PRIVATE diagnostics.cpp exact_sum.cpp front.cpp grain_reduction.cpp grain_series.cpp
                                        rest_criterion.cpp)
