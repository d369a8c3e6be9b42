# Project-wide warning and sanitizer flags, as INTERFACE targets (no global flag edits).
add_library(tagnav_warnings INTERFACE)
add_library(tagnav::warnings ALIAS tagnav_warnings)
target_compile_options(tagnav_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)

add_library(tagnav_sanitize INTERFACE)
add_library(tagnav::sanitize ALIAS tagnav_sanitize)
if(TAGNAV_SANITIZE)
  target_compile_options(tagnav_sanitize INTERFACE -fsanitize=address,undefined
                                                   -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(tagnav_sanitize INTERFACE -fsanitize=address,undefined)
endif()

# The test executables and the CLI's own sources (not the libraries, whose code the tests run
# hot) compile at -O0 under the sanitizers: their objects are 20-60 % cheaper to build there
# (ukf_test 60 -> 47 s, dataset_v2_test 19 -> 9 s, cmd_benchmark 59 -> 23 s CPU) for about
# 50 s more CPU over the whole ASan test run; ASan and UBSan check -O0 code at least as
# thoroughly. docs/performance.md "Build time".
add_library(tagnav_sanitize_drivers INTERFACE)
add_library(tagnav::sanitize_drivers ALIAS tagnav_sanitize_drivers)
if(TAGNAV_SANITIZE)
  target_compile_options(tagnav_sanitize_drivers INTERFACE -O0)
endif()
