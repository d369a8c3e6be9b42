# Compiles every header installed under <prefix>/include/tagnav on its own, against the
# installed package only (the source tree is not on the include path), with tagnav's warning
# flags: a public header that includes a private one (src/**/*.hpp), a header that is not
# self-contained, or one that warns in a consumer's build fails here. CTest: install.headers.
cmake_minimum_required(VERSION 3.25)
project(tagnav_header_check LANGUAGES CXX)

find_package(tagnav REQUIRED)
if(NOT TAGNAV_PREFIX)
  message(FATAL_ERROR "pass -DTAGNAV_PREFIX=<install prefix>")
endif()
file(GLOB_RECURSE headers RELATIVE "${TAGNAV_PREFIX}/include" "${TAGNAV_PREFIX}/include/tagnav/*.hpp")
list(LENGTH headers count)
if(count EQUAL 0)
  message(FATAL_ERROR "no headers under ${TAGNAV_PREFIX}/include/tagnav")
endif()
message(STATUS "checking ${count} installed headers")
set(units "")
foreach(header IN LISTS headers)
  string(MAKE_C_IDENTIFIER "${header}" name)
  set(unit "${CMAKE_CURRENT_BINARY_DIR}/units/${name}.cpp")
  # Twice: the second include must be a no-op (#pragma once).
  file(CONFIGURE OUTPUT "${unit}" CONTENT "#include <${header}>\n#include <${header}>\n" @ONLY)
  list(APPEND units "${unit}")
endforeach()
add_library(header_check OBJECT ${units})
target_link_libraries(header_check PRIVATE tagnav::tagnav)
target_compile_options(header_check PRIVATE -Wall -Wextra -Wpedantic -Werror)
