# CTest cases of the installed package (issue 16), all against one prefix inside the build
# directory so that nothing outside it is touched:
#   install.prefix       cmake --install into build/<preset>/install-test/prefix (fixture)
#   install.headers      every installed header compiles on its own against the prefix only
#   install.example_cpp  examples/cpp configured, built and run against the prefix; its
#                        estimates.csv must equal the installed CLI's byte for byte
# python/CMakeLists.txt adds python.install_import (import tagnav from the prefix).
set(TAGNAV_INSTALL_TEST_DIR "${PROJECT_BINARY_DIR}/install-test")
set(TAGNAV_INSTALL_TEST_PREFIX "${TAGNAV_INSTALL_TEST_DIR}/prefix")
set(tagnav_consumer_script "${PROJECT_SOURCE_DIR}/cmake/TagnavConsumerTest.cmake")
# The consumer builds compile through ccache too when the project does (same cache).
set(tagnav_consumer_launcher "")
if(TAGNAV_CCACHE AND TAGNAV_CCACHE_PROGRAM)
  set(tagnav_consumer_launcher "${CMAKE_COMMAND}|-E|env|CCACHE_BASEDIR=${TAGNAV_INSTALL_TEST_DIR}|CCACHE_NOHASHDIR=true|${TAGNAV_CCACHE_PROGRAM}")
endif()
set(tagnav_consumer_args "-DPREFIX=${TAGNAV_INSTALL_TEST_PREFIX}" "-DGENERATOR=${CMAKE_GENERATOR}"
    "-DCXX=${CMAKE_CXX_COMPILER}" "-DLAUNCHER=${tagnav_consumer_launcher}")
# Configure + build of a project: minutes on a loaded 2-core machine, above the presets' 300 s.
set(tagnav_consumer_timeout 1200)

add_test(NAME install.prefix
         COMMAND "${CMAKE_COMMAND}" -DMODE=install "-DBUILD_DIR=${PROJECT_BINARY_DIR}"
                 "-DPREFIX=${TAGNAV_INSTALL_TEST_PREFIX}" -P "${tagnav_consumer_script}")
set_tests_properties(install.prefix PROPERTIES FIXTURES_SETUP tagnav_installed LABELS install)

set(example_dataset "${PROJECT_SOURCE_DIR}/tests/data/valid_small")
add_test(NAME install.example_cpp
         COMMAND "${CMAKE_COMMAND}" -DMODE=project ${tagnav_consumer_args}
                 "-DBUILD_TYPE=${CMAKE_BUILD_TYPE}" "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}/examples/cpp"
                 "-DBINARY_DIR=${TAGNAV_INSTALL_TEST_DIR}/example_cpp"
                 "-DRUN=@BINARY_DIR@/locate_drive|${example_dataset}|fusion-ekf|@BINARY_DIR@/example.csv"
                 "-DRUN2=@PREFIX@/bin/tagnav|locate|${example_dataset}|--method|fusion-ekf|-o|@BINARY_DIR@/cli.csv"
                 "-DCOMPARE=@BINARY_DIR@/example.csv|@BINARY_DIR@/cli.csv"
                 -P "${tagnav_consumer_script}")
set_tests_properties(install.example_cpp PROPERTIES FIXTURES_REQUIRED tagnav_installed
                     LABELS install PASS_REGULAR_EXPRESSION "identical: "
                     TIMEOUT ${tagnav_consumer_timeout})

# Under ASan the headers are the same files as in any build, and compiling each again with
# sanitizer flags checks nothing about memory: the header check runs in the other presets.
if(NOT TAGNAV_SANITIZE)
  add_test(NAME install.headers
           COMMAND "${CMAKE_COMMAND}" -DMODE=project ${tagnav_consumer_args}
                   # no optimisation: parsing is what is checked, code generation only costs
                   "-DBUILD_TYPE=" "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}/cmake/header_check"
                   "-DBINARY_DIR=${TAGNAV_INSTALL_TEST_DIR}/header_check"
                   -P "${tagnav_consumer_script}")
  set_tests_properties(install.headers PROPERTIES FIXTURES_REQUIRED tagnav_installed LABELS install
                       TIMEOUT ${tagnav_consumer_timeout})
endif()
