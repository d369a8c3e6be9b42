cmake_minimum_required(VERSION 3.25)
project(tagnav VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "RFID + in-vehicle sensor positioning where GPS fails")

option(TAGNAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TAGNAV_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(TAGNAV_BUILD_SLOW_TESTS "Build the long statistical tests (*_slow_test.cpp, CTest label slow)" ON)
option(TAGNAV_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TAGNAV_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
option(TAGNAV_BUILD_PYTHON "Build the Python module (python/) when pybind11 and numpy are found" ON)
# Exact compile-time sizes for the filters' 1-6-row updates (filter/update_rows.hpp): the
# fastest path, but 6 more instantiations of every EKF/UKF update per call site. Off by
# default under the sanitizers, where they dominated the build (docs/performance.md, "Build
# time"); results are equal to rounding either way.
if(TAGNAV_SANITIZE)
  set(tagnav_exact_rows_default OFF)
else()
  set(tagnav_exact_rows_default ON)
endif()
option(TAGNAV_FILTER_EXACT_ROWS "Exact-size filter update paths (OFF: fixed-capacity only)"
       ${tagnav_exact_rows_default})

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Debian 12 ships GeographicLib's CMake find-module (not a config file) here.
list(APPEND CMAKE_MODULE_PATH "/usr/share/cmake/geographiclib" "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GeographicLib REQUIRED)
# An imported target over whatever GeographicLib provides (Debian: a find-module giving only
# variables), so the exported package names a target, not this machine's library path.
include(cmake/TagnavGeographicLib.cmake)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nanoflann REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

include(cmake/TagnavWarnings.cmake)

# Compile through ccache when it is installed (scripts/install-deps.sh installs it): a rebuild
# of an unchanged file, also from another checkout on the same machine (CI clones), is a cache
# hit. CCACHE_BASEDIR makes the cache key independent of where the tree is checked out.
# Off unless asked for; the presets in CMakePresets.json ask for it.
option(TAGNAV_CCACHE "Compile through ccache when it is found" OFF)
find_program(TAGNAV_CCACHE_PROGRAM ccache)
if(TAGNAV_CCACHE AND TAGNAV_CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CMAKE_COMMAND};-E;env;CCACHE_BASEDIR=${PROJECT_SOURCE_DIR};CCACHE_NOHASHDIR=true;${TAGNAV_CCACHE_PROGRAM}")
endif()

add_subdirectory(src)
add_subdirectory(apps/tagnav)
if(TAGNAV_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
# cmake --install: headers, every module library, the CLI and the CMake package (tagnav::*).
include(cmake/TagnavInstall.cmake)

if(TAGNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
  include(cmake/TagnavInstallTests.cmake)
endif()

# After the tests block: its CTest cases need enable_testing() first.
if(TAGNAV_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(TAGNAV_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
