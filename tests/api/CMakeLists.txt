grainflow_add_gtest(NAME test_api LABEL unit
  SOURCES test_parameters.cpp test_spec_io.cpp test_validation.cpp test_presets.cpp test_schema.cpp
          test_hash.cpp test_sha256.cpp test_json_input.cpp test_estimate_limits.cpp test_sweep_fit.cpp
  LIBS grainflow_api)

# api/openapi.yaml checked by a maintained validator: @apidevtools/swagger-parser (OpenAPI 3.1 structure and
# $refs) and Ajv 2020-12 strict (every schema compiles), from npm as pinned in tests/api/openapi/package-lock.json
# (`npm ci` into <build>/openapi-npm, as the dashboard does). The daemon's answers are checked against the
# response schemas by the Python client's tests (tests/client/python).
find_program(GRAINFLOW_NODE node)
find_program(GRAINFLOW_NPM npm)
if(NOT GRAINFLOW_NODE OR NOT GRAINFLOW_NPM)
  message(WARNING "tests/api: node or npm not found (deploy/install-deps.sh installs them); OpenAPI check not registered")
  return()
endif()
set(openapi_npm_dir ${CMAKE_BINARY_DIR}/openapi-npm)
add_custom_command(
  OUTPUT ${openapi_npm_dir}/node_modules/.package-lock.json
  COMMAND ${CMAKE_COMMAND} -E make_directory ${openapi_npm_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/openapi/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/openapi/package-lock.json ${openapi_npm_dir}
  COMMAND ${CMAKE_COMMAND} -E chdir ${openapi_npm_dir} ${GRAINFLOW_NPM} ci --prefer-offline --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${openapi_npm_dir}/node_modules/.package-lock.json
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/openapi/package.json ${CMAKE_CURRENT_SOURCE_DIR}/openapi/package-lock.json
  COMMENT "openapi check: npm ci (@apidevtools/swagger-parser, ajv)"
  VERBATIM)
add_custom_target(openapi-npm ALL DEPENDS ${openapi_npm_dir}/node_modules/.package-lock.json)
add_test(NAME api.openapi_validate
         COMMAND ${GRAINFLOW_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/openapi/validate_openapi.mjs
                 --openapi ${PROJECT_SOURCE_DIR}/api/openapi.yaml --modules ${openapi_npm_dir})
set_tests_properties(api.openapi_validate PROPERTIES LABELS integration TIMEOUT 120)
