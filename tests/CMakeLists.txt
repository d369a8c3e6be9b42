# tagnav_add_test(NAME MODULE SOURCES...) — one GoogleTest executable, tests discovered into CTest.
# Unit tests of module M link tagnav::M only, so one module's tests build without the others.
function(tagnav_add_test name module)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tagnav::${module} GTest::gmock GTest::gtest_main
                                        tagnav::warnings tagnav::sanitize)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "TAGNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# One test executable per module folder under tests/unit (keeps link count low on 2 cores).
file(GLOB unit_modules RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/unit" "${CMAKE_CURRENT_SOURCE_DIR}/unit/*")
foreach(module IN LISTS unit_modules)
  file(GLOB module_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/*_test.cpp")
  if(module_tests)
    tagnav_add_test(tagnav_${module}_tests ${module} ${module_tests})
  endif()
endforeach()

add_subdirectory(cli)
