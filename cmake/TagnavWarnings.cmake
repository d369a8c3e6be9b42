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
