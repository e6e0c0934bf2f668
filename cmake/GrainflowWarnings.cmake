# Project-wide warning and sanitizer flags, applied to every grainflow target through grainflow_options.
add_library(grainflow_options INTERFACE)
target_compile_options(grainflow_options INTERFACE -Wall -Wextra -Wpedantic)
# GCC 12 reports false -Wrestrict positives inside libstdc++'s std::string operator+ at -O3
# (GCC bug 105651, fixed in GCC 13); keep the warning for other compilers.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(grainflow_options INTERFACE -Wno-restrict)
endif()
if(GRAINFLOW_WERROR)
  target_compile_options(grainflow_options INTERFACE -Werror)
endif()
if(GRAINFLOW_SANITIZE)
  target_compile_options(grainflow_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                     -fno-sanitize-recover=undefined)
  target_link_options(grainflow_options INTERFACE -fsanitize=address,undefined)
endif()
if(GRAINFLOW_TSAN)
  # -Wno-tsan: GCC warns that ThreadSanitizer does not model the std::atomic_thread_fence in Boost.Asio's
  # fenced blocks; Asio's reactor hands handlers between threads under mutexes, which it does model.
  target_compile_options(grainflow_options INTERFACE -fsanitize=thread -fno-omit-frame-pointer -Wno-tsan)
  target_link_options(grainflow_options INTERFACE -fsanitize=thread)
endif()
