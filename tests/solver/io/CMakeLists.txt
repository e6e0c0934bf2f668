grainflow_add_gtest(NAME test_result_file LABEL unit SOURCES test_result_file.cpp LIBS grainflow_solver)
# ParaView (Debian's paraview / python3-paraview) reads a tiny result's XDMF sidecar: time values, grains and the
# solid fraction on the CFD grid against h5py; and bench/paraview/render_snapshot.py renders it to PNG (through
# Xvfb). Registered without pvpython too, so that its absence fails the test.
find_program(GRAINFLOW_PVPYTHON pvpython)
add_test(NAME paraview.xdmf
         COMMAND ${GRAINFLOW_PVPYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/paraview_xdmf_test.py
                 --grainflow $<TARGET_FILE:grainflow> --work ${CMAKE_BINARY_DIR}/test-artifacts/paraview
                 --packing-cache ${CMAKE_BINARY_DIR}/test-packing-cache
                 --render ${PROJECT_SOURCE_DIR}/bench/paraview/render_snapshot.py)
set_tests_properties(paraview.xdmf PROPERTIES LABELS integration TIMEOUT 300)
