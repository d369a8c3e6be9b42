# One GoogleTest executable, tests discovered into CTest.
# Unit tests of module M link tagnav::M only, so one module's tests build without the others.
# tagnav_add_test(NAME MODULE SOURCES... [LABELS label...])
function(tagnav_add_test name module)
  cmake_parse_arguments(ARG "" "" "LABELS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE tagnav::${module} GTest::gmock GTest::gtest_main
                                        tagnav::warnings tagnav::sanitize tagnav::sanitize_drivers)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  set(properties ENVIRONMENT "TAGNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(ARG_LABELS)
    list(APPEND properties LABELS "${ARG_LABELS}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()

# One test executable per module folder under tests/unit (keeps link count low on 2 cores).
# Long statistical checks live in *_slow_test.cpp files: a second executable per module whose
# tests carry the CTest label `slow` (run by `ctest --preset release`, skipped under ASan in CI
# with `-LE slow` and not even built there: TAGNAV_BUILD_SLOW_TESTS=OFF in the asan preset,
# since they add minutes and check numbers, not memory safety).
file(GLOB unit_modules RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/unit" "${CMAKE_CURRENT_SOURCE_DIR}/unit/*")
foreach(module IN LISTS unit_modules)
  file(GLOB module_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/*_test.cpp")
  file(GLOB module_slow_tests CONFIGURE_DEPENDS
       "${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/*_slow_test.cpp")
  # The allocation tests count malloc calls through an interposed allocator, which a sanitizer
  # build cannot have: four of the file's six tests skip there, and the other two
  # (DiagnosticsOnlyWhenAsked) check which diagnostics an update fills, not memory, and run in
  # the release suite. The file is one of the costliest objects under ASan (86 s CPU, session
  # 6 CI): leave it out of sanitizer builds.
  if(TAGNAV_SANITIZE)
    list(REMOVE_ITEM module_tests "${CMAKE_CURRENT_SOURCE_DIR}/unit/filter/allocation_test.cpp")
  endif()
  if(module_slow_tests)
    list(REMOVE_ITEM module_tests ${module_slow_tests})
  endif()
  if(module_slow_tests AND TAGNAV_BUILD_SLOW_TESTS)
    tagnav_add_test(tagnav_${module}_slow_tests ${module} ${module_slow_tests} LABELS slow)
  endif()
  if(module_tests)
    tagnav_add_test(tagnav_${module}_tests ${module} ${module_tests})
  endif()
endforeach()

# simulate_test.cpp lists scenarios/ at test discovery, which runs without the CTest
# environment: it gets the source tree on its command line (not from __FILE__, which ccache's
# base-dir rewrite makes relative to the build directory).
set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/unit/sim/simulate_test.cpp"
                            PROPERTIES COMPILE_DEFINITIONS "TAGNAV_TEST_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

add_subdirectory(cli)

# The module direction of docs/architecture.md for #include lines (the linker checks it only
# for libraries): every tagnav header a module includes belongs to it or to a dependency.
add_test(NAME architecture.include_direction
         COMMAND "${CMAKE_COMMAND}" "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}" -P
                 "${CMAKE_CURRENT_SOURCE_DIR}/tools/check_include_direction.cmake")
