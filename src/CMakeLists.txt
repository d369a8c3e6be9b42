# One library, one folder per module. Sources are globbed per module folder so that adding a
# concept file (src/<module>/<concept>.cpp) needs no CMake edit; CONFIGURE_DEPENDS re-globs.
set(TAGNAV_MODULES core math geo site io ranging sim filter estimators eval)
set(TAGNAV_SOURCES "")
foreach(module IN LISTS TAGNAV_MODULES)
  file(GLOB module_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp")
  list(APPEND TAGNAV_SOURCES ${module_sources})
endforeach()

add_library(tagnav STATIC ${TAGNAV_SOURCES})
add_library(tagnav::tagnav ALIAS tagnav)
target_include_directories(tagnav PUBLIC "${PROJECT_SOURCE_DIR}/include")
target_compile_definitions(tagnav PUBLIC TAGNAV_VERSION="${PROJECT_VERSION}")
target_link_libraries(tagnav
  PUBLIC Eigen3::Eigen yaml-cpp
  PUBLIC nanoflann::nanoflann
  PRIVATE ${GeographicLib_LIBRARIES} tagnav::warnings tagnav::sanitize)
target_include_directories(tagnav PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(tagnav INTERFACE tagnav::sanitize)
