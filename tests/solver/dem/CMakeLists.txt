# DEM tests (grainflow_add_gtest). unit: fast, also under ASan; verification: physics vs analytic/reference.
grainflow_add_gtest(NAME test_dem_impact LABEL verification SOURCES test_dem_impact.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_dem_friction LABEL verification SOURCES test_dem_friction.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_dem_gas LABEL verification SOURCES test_dem_gas.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_dem_unit LABEL unit SOURCES test_dem_unit.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_pair_batch LABEL unit SOURCES test_pair_batch.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_dem_threads LABEL verification SOURCES test_dem_threads.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_dem_packing LABEL verification SOURCES test_dem_packing.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_dem_quench LABEL unit SOURCES test_dem_quench.cpp LIBS grainflow_solver)
# the same packing checks on a larger column (excluded from CI)
grainflow_add_gtest(NAME test_dem_packing_slow LABEL slow SOURCES test_dem_packing.cpp LIBS grainflow_solver)
target_compile_definitions(test_dem_packing_slow PRIVATE GRAINFLOW_DEM_SLOW=1)
grainflow_add_gtest(NAME test_dem_state LABEL unit SOURCES test_dem_state.cpp LIBS grainflow_solver)
# A rank's grains changed in place at a migration (Engine::exchange_grains).
grainflow_add_gtest(NAME test_grain_exchange LABEL unit SOURCES test_grain_exchange.cpp LIBS grainflow_solver)
# Angle of repose against mu and mu_r (the mu_r calibration test): a small column in CI, the table in `slow`.
grainflow_add_gtest(NAME test_dem_repose LABEL verification TIMEOUT 900 SOURCES test_dem_repose.cpp
                    LIBS grainflow_solver)
grainflow_add_gtest(NAME test_dem_repose_slow LABEL slow TIMEOUT 3600 SOURCES test_dem_repose.cpp
                    LIBS grainflow_solver)
target_compile_definitions(test_dem_repose_slow PRIVATE GRAINFLOW_DEM_SLOW)
# Golden regression: final states compared bit for bit with tests/solver/golden/data (regenerate.sh there).
# Its 2-thread runs wait at many short barriers: passive waiting keeps them fast while ctest runs another
# test on the other core (spinning threads then lose their time slice, 20x slower).
grainflow_add_gtest(NAME test_dem_golden LABEL unit SOURCES test_dem_golden.cpp LIBS grainflow_solver
                    ENVIRONMENT OMP_WAIT_POLICY=passive)
# The linear spring-dashpot normal part against the damped harmonic oscillator.
grainflow_add_gtest(NAME test_dem_hooke LABEL verification SOURCES test_dem_hooke.cpp LIBS grainflow_solver)
# Balanced DEM sub-domains: the cut placement in CI; the imbalance through a column collapse in `slow`.
grainflow_add_gtest(NAME test_domain_cuts LABEL unit SOURCES test_domain_cuts.cpp LIBS grainflow_solver)
grainflow_add_gtest(NAME test_domain_cuts_slow LABEL slow TIMEOUT 1800 SOURCES test_domain_cuts.cpp
                    LIBS grainflow_solver)
target_compile_definitions(test_domain_cuts_slow PRIVATE GRAINFLOW_DEM_SLOW=1)
