# cmake -P script behind the install.* CTest cases (cmake/TagnavInstallTests.cmake).
#   MODE=install   : PREFIX is emptied, then `cmake --install BUILD_DIR --prefix PREFIX`.
#   MODE=project   : configures SOURCE_DIR into BINARY_DIR against PREFIX (CMAKE_PREFIX_PATH)
#                    and builds it; then, when RUN is given (a ;-list command line with
#                    @BINARY_DIR@ / @PREFIX@ placeholders), runs it, and when COMPARE is given
#                    (two files), requires them byte-identical. RUN2 is a second command.
# Lists arrive with '|' between their items (a ';' would split the CTest argument).
cmake_minimum_required(VERSION 3.25)
foreach(list_argument IN ITEMS RUN RUN2 COMPARE LAUNCHER)
  if(DEFINED ${list_argument})
    string(REPLACE "|" ";" ${list_argument} "${${list_argument}}")
  endif()
endforeach()

function(run_checked)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(JOIN " " command_line ${ARGN})
  message("$ ${command_line}\n${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${command_line}")
  endif()
endfunction()

if(MODE STREQUAL "install")
  file(REMOVE_RECURSE "${PREFIX}")
  run_checked("${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${PREFIX}")
  if(NOT EXISTS "${PREFIX}/lib/cmake/tagnav/tagnavConfig.cmake")
    message(FATAL_ERROR "no tagnavConfig.cmake under ${PREFIX}/lib/cmake/tagnav")
  endif()
elseif(MODE STREQUAL "project")
  set(configure "${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${BINARY_DIR}" -G "${GENERATOR}"
                "-DCMAKE_PREFIX_PATH=${PREFIX}" "-DTAGNAV_PREFIX=${PREFIX}"
                "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}" "-DCMAKE_CXX_COMPILER=${CXX}"
                "-DCMAKE_CXX_STANDARD=20" "-DCMAKE_CXX_STANDARD_REQUIRED=ON"
                "-DCMAKE_CXX_EXTENSIONS=OFF")
  if(LAUNCHER)
    # A launcher is a list; one -D argument cannot carry its ';', an initial cache file can.
    file(MAKE_DIRECTORY "${BINARY_DIR}")
    file(WRITE "${BINARY_DIR}/launcher.cmake"
         "set(CMAKE_CXX_COMPILER_LAUNCHER \"${LAUNCHER}\" CACHE STRING \"\")\n")
    list(APPEND configure -C "${BINARY_DIR}/launcher.cmake")
  endif()
  run_checked(${configure})
  run_checked("${CMAKE_COMMAND}" --build "${BINARY_DIR}" -j 2)
  if(RUN)
    string(REPLACE "@BINARY_DIR@" "${BINARY_DIR}" RUN "${RUN}")
    string(REPLACE "@PREFIX@" "${PREFIX}" RUN "${RUN}")
    run_checked(${RUN})
  endif()
  if(RUN2)
    string(REPLACE "@BINARY_DIR@" "${BINARY_DIR}" RUN2 "${RUN2}")
    string(REPLACE "@PREFIX@" "${PREFIX}" RUN2 "${RUN2}")
    run_checked(${RUN2})
  endif()
  if(COMPARE)
    string(REPLACE "@BINARY_DIR@" "${BINARY_DIR}" COMPARE "${COMPARE}")
    list(GET COMPARE 0 first)
    list(GET COMPARE 1 second)
    execute_process(COMMAND "${CMAKE_COMMAND}" -E compare_files "${first}" "${second}"
                    RESULT_VARIABLE different)
    if(different)
      message(FATAL_ERROR "${first} and ${second} differ")
    endif()
    message("identical: ${first} ${second}")
  endif()
else()
  message(FATAL_ERROR "MODE must be install or project")
endif()
