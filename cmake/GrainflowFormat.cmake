# clang-format targets: `format` rewrites the tree, `format-check` fails on any unformatted file.
find_program(CLANG_FORMAT_EXE NAMES clang-format clang-format-14)
if(CLANG_FORMAT_EXE)
  file(GLOB_RECURSE GRAINFLOW_FORMAT_FILES CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/api/*.cpp ${PROJECT_SOURCE_DIR}/api/*.hpp
       ${PROJECT_SOURCE_DIR}/solver/*.cpp ${PROJECT_SOURCE_DIR}/solver/*.hpp
       ${PROJECT_SOURCE_DIR}/server/*.cpp ${PROJECT_SOURCE_DIR}/server/*.hpp
       ${PROJECT_SOURCE_DIR}/client/*.cpp ${PROJECT_SOURCE_DIR}/client/*.hpp
       ${PROJECT_SOURCE_DIR}/bench/*.cpp ${PROJECT_SOURCE_DIR}/bench/*.hpp
       ${PROJECT_SOURCE_DIR}/tests/*.cpp ${PROJECT_SOURCE_DIR}/tests/*.hpp)
  add_custom_target(format COMMAND ${CLANG_FORMAT_EXE} -i ${GRAINFLOW_FORMAT_FILES}
                    COMMENT "clang-format: rewriting sources")
  add_custom_target(format-check COMMAND ${CLANG_FORMAT_EXE} --dry-run -Werror ${GRAINFLOW_FORMAT_FILES}
                    COMMENT "clang-format: checking sources")
endif()
