# DEM tests (grainflow_add_gtest).
