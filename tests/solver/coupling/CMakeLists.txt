# CFD-DEM coupling tests. unit: drag law and grain-to-cell mapping; verification: paper §4.2 settling,
# momentum balance, Ergun, hindered settling, submerged column at rest.
grainflow_add_gtest(NAME test_coupling_unit LABEL unit
  SOURCES test_coupling_unit.cpp test_coupling_state.cpp test_coupling_time_step.cpp
  LIBS grainflow_solver)
grainflow_add_gtest(NAME test_coupling_verification LABEL verification
  SOURCES test_coupling_settling.cpp test_coupling_rest.cpp
  LIBS grainflow_solver)
# Ergun packed bed and hindered settling (test_coupling_beds.cpp; bed_test_util.hpp builds the grains).
grainflow_add_gtest(NAME test_coupling_beds LABEL verification
  SOURCES test_coupling_beds.cpp
  LIBS grainflow_solver)
# Golden regression of a tiny submerged box, compared bit for bit with tests/solver/golden/data.
grainflow_add_gtest(NAME test_coupling_golden LABEL unit SOURCES test_coupling_golden.cpp LIBS grainflow_solver)
