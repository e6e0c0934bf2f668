# The web dashboard served by grainflowd at /: plain ES modules + uPlot, no bundler.
# `npm ci` runs into ${CMAKE_BINARY_DIR}/dashboard-npm when its node_modules is missing or older than the
# lockfile; tools/build.mjs copies the app and uPlot's dist files, content-hashed, to ${CMAKE_BINARY_DIR}/dashboard
# (grainflowd's default --dashboard-dir).
find_program(GRAINFLOW_NODE node)
find_program(GRAINFLOW_NPM npm)
if(NOT GRAINFLOW_NODE OR NOT GRAINFLOW_NPM)
  message(WARNING "dashboard: node or npm not found (deploy/install-deps.sh installs nodejs and npm); "
                  "grainflowd will answer / with how to build it")
  return()
endif()

set(GRAINFLOW_DASHBOARD_NPM_DIR ${CMAKE_BINARY_DIR}/dashboard-npm CACHE INTERNAL "node_modules of the dashboard")
set(npm_dir ${GRAINFLOW_DASHBOARD_NPM_DIR})
set(out_dir ${CMAKE_BINARY_DIR}/dashboard)

add_custom_command(
  OUTPUT ${npm_dir}/node_modules/.package-lock.json
  COMMAND ${CMAKE_COMMAND} -E make_directory ${npm_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${npm_dir}
  COMMAND ${CMAKE_COMMAND} -E chdir ${npm_dir} ${GRAINFLOW_NPM} ci --prefer-offline --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${npm_dir}/node_modules/.package-lock.json
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "dashboard: npm ci (uplot, playwright-core)"
  VERBATIM)

file(GLOB dashboard_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
add_custom_command(
  OUTPUT ${out_dir}/.stamp
  COMMAND ${GRAINFLOW_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/build.mjs --src ${CMAKE_CURRENT_SOURCE_DIR}/src
          --modules ${npm_dir}/node_modules --out ${out_dir}
  DEPENDS ${dashboard_sources} ${CMAKE_CURRENT_SOURCE_DIR}/tools/build.mjs
          ${npm_dir}/node_modules/.package-lock.json
  COMMENT "dashboard: hashed assets into ${out_dir}"
  VERBATIM)
add_custom_target(dashboard ALL DEPENDS ${out_dir}/.stamp)
