# deploy/: the systemd unit, the install script, the Dockerfile, and the Slurm executor (unit + real Slurm).
grainflow_add_gtest(NAME test_deploy_unit LABEL unit
  SOURCES test_slurm_executor.cpp test_dockerfile.cpp LIBS grainflow_server)
target_compile_definitions(test_deploy_unit PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                           GRAINFLOW_CLI="$<TARGET_FILE:grainflow>")
add_dependencies(test_deploy_unit grainflowd grainflow)
grainflow_add_gtest(NAME test_systemd_unit LABEL integration SOURCES test_systemd_unit.cpp LIBS grainflow_server)
target_compile_definitions(test_systemd_unit PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>")
add_dependencies(test_systemd_unit grainflowd grainflow)
grainflow_add_gtest(NAME test_slurm_localhost LABEL integration TIMEOUT 900 SOURCES test_slurm_localhost.cpp
                    LIBS grainflow_server)
target_compile_definitions(test_slurm_localhost PRIVATE GRAINFLOWD="$<TARGET_FILE:grainflowd>"
                           GRAINFLOW_CLI="$<TARGET_FILE:grainflow>"
                           GRAINFLOW_TEST_CACHE="${CMAKE_BINARY_DIR}/test-packing-cache")
add_dependencies(test_slurm_localhost grainflowd grainflow)
# The container image built (buildah, on a debootstrap'ed Debian 12 base: no registry needed) and run (podman):
# /healthz, a tiny job with the token secret, result.h5, the unprivileged user, the volume across a new
# container. Labels container and slow: a full build of the project inside the image takes longer than CI's
# budget (the timing is in README.md, "Container").
add_test(NAME deploy.container COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container_test.sh)
set_tests_properties(deploy.container PROPERTIES LABELS "container;slow" TIMEOUT 5400)
# One run on two MPI hosts joined by a veth pair between two network namespaces (root only; skipped
# otherwise), bit for bit against the same run on two local ranks (mpi_two_namespaces.sh says how).
if(GRAINFLOW_MPI)
  add_test(NAME deploy.mpi_two_namespaces
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_two_namespaces.sh $<TARGET_FILE:grainflow>
                   ${CMAKE_BINARY_DIR}/test-packing-cache ${CMAKE_BINARY_DIR}/test-artifacts/mpi_two_namespaces)
  set_tests_properties(deploy.mpi_two_namespaces PROPERTIES LABELS "mpi;integration" TIMEOUT 300
                       SKIP_RETURN_CODE 77)
endif()
