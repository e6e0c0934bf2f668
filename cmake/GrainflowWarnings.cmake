# Project-wide warning and sanitizer flags, applied to every grainflow target through grainflow_options.
add_library(grainflow_options INTERFACE)
target_compile_options(grainflow_options INTERFACE -Wall -Wextra -Wpedantic)
if(GRAINFLOW_WERROR)
  target_compile_options(grainflow_options INTERFACE -Werror)
endif()
if(GRAINFLOW_SANITIZE)
  target_compile_options(grainflow_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                     -fno-sanitize-recover=undefined)
  target_link_options(grainflow_options INTERFACE -fsanitize=address,undefined)
endif()
