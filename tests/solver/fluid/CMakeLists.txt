# Fluid tests (grainflow_add_gtest).
