# The Python package `tagnav` (docs/python.md): python/tagnav/*.py around the extension module
# tagnav._tagnav (pybind11, python/src/). Built when pybind11 and numpy are found for the
# chosen interpreter, skipped with a message otherwise; never under TAGNAV_SANITIZE (an ASan
# extension module needs libasan preloaded into an uninstrumented python3: the ASan preset
# tests the C++ code, the release preset the binding).
#
# Which python3: Debian's numpy, pybind11 and pytest (python3-numpy, pybind11-dev,
# python3-pytest) belong to /usr/bin/python3, while `python3` on PATH may be another
# interpreter (e.g. pyenv's) without them. Unless Python3_EXECUTABLE is given, the build uses
# /usr/bin/python3 when it exists. Another interpreter: -DPython3_EXECUTABLE=/path/python3
# (it needs numpy, and pybind11's CMake files must still be found).
if(TAGNAV_SANITIZE)
  message(STATUS "tagnav Python module: skipped under TAGNAV_SANITIZE (see python/CMakeLists.txt)")
  return()
endif()

if(NOT DEFINED Python3_EXECUTABLE AND EXISTS "/usr/bin/python3")
  set(Python3_EXECUTABLE "/usr/bin/python3" CACHE FILEPATH "Python interpreter of the tagnav module")
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(STATUS "tagnav Python module: skipped (no Python 3 interpreter with development files; "
                 "Debian: python3-dev)")
  return()
endif()
# pybind11 finds Python through FindPython (the interpreter chosen above), not its own module.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "tagnav Python module: skipped (pybind11 not found; Debian: pybind11-dev)")
  return()
endif()
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy; print(numpy.__version__)"
                RESULT_VARIABLE numpy_missing OUTPUT_VARIABLE numpy_version
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(numpy_missing)
  message(STATUS "tagnav Python module: skipped (numpy not importable by ${Python3_EXECUTABLE}; "
                 "Debian: python3-numpy)")
  return()
endif()
message(STATUS "tagnav Python module: ${Python3_EXECUTABLE} (Python ${Python3_VERSION}, "
               "numpy ${numpy_version}, pybind11 ${pybind11_VERSION})")

# The extension links the modules it binds; a shared object needs position-independent code in
# them. Only these static libraries get -fPIC (the rest of the build is unchanged), and
# -fno-semantic-interposition keeps GCC inlining and calling their functions directly as
# without -fPIC: nothing interposes symbols of a static library.
# The modules the binding uses, and every static library they link (transitively).
set(tagnav_python_modules core math geo site io ranging sim filter estimators eval)
if(TARGET tagnav_bound)
  list(APPEND tagnav_python_modules bound)
endif()
set(pic_queue ${tagnav_python_modules})
set(pic_targets "")
while(pic_queue)
  list(POP_FRONT pic_queue module)
  if(module IN_LIST pic_targets)
    continue()
  endif()
  list(APPEND pic_targets ${module})
  get_target_property(dependencies tagnav_${module} LINK_LIBRARIES)
  foreach(dependency IN LISTS dependencies)
    if(dependency MATCHES "^tagnav_([a-z_]+)$" AND TARGET "${dependency}")
      get_target_property(type "${dependency}" TYPE)
      if(type STREQUAL "STATIC_LIBRARY")
        list(APPEND pic_queue ${CMAKE_MATCH_1})
      endif()
    endif()
  endforeach()
endwhile()
foreach(module IN LISTS pic_targets)
  get_target_property(type tagnav_${module} TYPE)
  if(type STREQUAL "STATIC_LIBRARY")
    set_target_properties(tagnav_${module} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(tagnav_${module} PRIVATE -fno-semantic-interposition)
  endif()
endforeach()
list(TRANSFORM tagnav_python_modules PREPEND tagnav:: OUTPUT_VARIABLE tagnav_python_targets)

file(GLOB binding_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
# NO_EXTRAS: no LTO / strip: the work is in the static libraries, which are not LTO objects,
# and an LTO link recompiles the binding serially (minutes on 2 cores).
pybind11_add_module(tagnav_python MODULE NO_EXTRAS ${binding_sources})
target_link_libraries(tagnav_python PRIVATE ${tagnav_python_targets} yaml-cpp tagnav::warnings)
set(TAGNAV_PYTHON_BUILD_DIR "${CMAKE_CURRENT_BINARY_DIR}")
set_target_properties(tagnav_python PROPERTIES OUTPUT_NAME _tagnav
                      LIBRARY_OUTPUT_DIRECTORY "${TAGNAV_PYTHON_BUILD_DIR}/tagnav")
# tagnav.bound (python/src/bound_binding.cpp) needs the bound module.
if(TARGET tagnav_bound)
  target_compile_definitions(tagnav_python PRIVATE TAGNAV_PYTHON_BOUND=1)
endif()

# The pure-Python part beside the extension, so that PYTHONPATH=build/<preset>/python imports
# the package from the build tree.
file(GLOB package_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tagnav/*.py")
set(package_copies "")
foreach(source IN LISTS package_sources)
  get_filename_component(name "${source}" NAME)
  set(copy "${TAGNAV_PYTHON_BUILD_DIR}/tagnav/${name}")
  add_custom_command(OUTPUT "${copy}" COMMAND "${CMAKE_COMMAND}" -E copy "${source}" "${copy}"
                     DEPENDS "${source}" COMMENT "python/tagnav/${name}")
  list(APPEND package_copies "${copy}")
endforeach()
add_custom_target(tagnav_python_package ALL DEPENDS ${package_copies})
add_dependencies(tagnav_python tagnav_python_package)

# Install: <prefix>/lib/python3.X/site-packages/tagnav (PYTHONPATH=<that site-packages>).
set(TAGNAV_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
    CACHE STRING "Where the tagnav Python package is installed, relative to the prefix")
install(TARGETS tagnav_python LIBRARY DESTINATION "${TAGNAV_PYTHON_INSTALL_DIR}/tagnav")
install(FILES ${package_sources} DESTINATION "${TAGNAV_PYTHON_INSTALL_DIR}/tagnav")

if(NOT TAGNAV_BUILD_TESTS)
  return()
endif()
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pytest"
                RESULT_VARIABLE pytest_missing OUTPUT_QUIET ERROR_QUIET)
if(pytest_missing)
  message(STATUS "tagnav Python tests: skipped (pytest not importable; Debian: python3-pytest)")
  return()
endif()
set(python_test_environment "PYTHONPATH=${TAGNAV_PYTHON_BUILD_DIR}"
    "TAGNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "TAGNAV_CLI=$<TARGET_FILE:tagnav_cli>"
    "MPLBACKEND=Agg" "PYTHONDONTWRITEBYTECODE=1")
# One CTest case per test file, so ctest -j2 spreads them and a failure names its file.
file(GLOB python_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py")
foreach(test_file IN LISTS python_tests)
  get_filename_component(test_name "${test_file}" NAME_WE)
  add_test(NAME python.${test_name}
           COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${test_file}"
           WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(python.${test_name} PROPERTIES ENVIRONMENT "${python_test_environment}"
                       LABELS python)
endforeach()

# The example script (examples/python): simulates, runs three methods, writes a PNG.
add_test(NAME python.example_notebook
         COMMAND "${Python3_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/python/compare_methods.py"
                 -o "${CMAKE_CURRENT_BINARY_DIR}/example/compare_methods.png")
set_tests_properties(python.example_notebook PROPERTIES ENVIRONMENT "${python_test_environment}"
                     LABELS python)

# import tagnav from the install prefix of cmake/TagnavInstallTests.cmake (fixture).
if(DEFINED TAGNAV_INSTALL_TEST_PREFIX)  # cmake/TagnavInstallTests.cmake ran
  add_test(NAME python.install_import
           COMMAND "${Python3_EXECUTABLE}" -c
                   "import tagnav, sys; ds = tagnav.read_dataset(sys.argv[1]); print(tagnav.__file__, len(ds.rfid))"
                   "${PROJECT_SOURCE_DIR}/tests/data/valid_small"
           # not the build tree's python/ directory: the current directory comes first on sys.path
           WORKING_DIRECTORY "${TAGNAV_INSTALL_TEST_DIR}")
  set_tests_properties(python.install_import PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${TAGNAV_INSTALL_TEST_PREFIX}/${TAGNAV_PYTHON_INSTALL_DIR}"
                       FIXTURES_REQUIRED tagnav_installed LABELS "python;install"
                       PASS_REGULAR_EXPRESSION "install-test/prefix/.*tagnav/__init__.py 6")
endif()
