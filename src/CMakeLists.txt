# One static library per module folder (src/<module>/*.cpp, globbed so a new concept file
# needs no CMake edit). Each module links only the modules to its left in the dependency
# order of docs/architecture.md, which the linker then enforces:
#   core -> math -> geo -> site -> io -> ranging -> sim | filter -> estimators -> eval -> report -> apps
# tagnav::tagnav is the whole library.
function(tagnav_module name)
  cmake_parse_arguments(ARG "" "" "DEPENDS;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp")
  set(target tagnav_${name})
  if(sources)
    add_library(${target} STATIC ${sources})
    target_include_directories(${target} PUBLIC "${PROJECT_SOURCE_DIR}/include")
    target_compile_definitions(${target} PUBLIC TAGNAV_VERSION="${PROJECT_VERSION}")
    list(TRANSFORM ARG_DEPENDS PREPEND tagnav_ OUTPUT_VARIABLE deps)
    target_link_libraries(${target} PUBLIC ${deps} ${ARG_PUBLIC_LIBS} tagnav::sanitize
                                    PRIVATE ${ARG_PRIVATE_LIBS} tagnav::warnings)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE "${PROJECT_SOURCE_DIR}/include")
    list(TRANSFORM ARG_DEPENDS PREPEND tagnav_ OUTPUT_VARIABLE deps)
    target_link_libraries(${target} INTERFACE ${deps} ${ARG_PUBLIC_LIBS})
  endif()
  add_library(tagnav::${name} ALIAS ${target})
endfunction()

tagnav_module(core PUBLIC_LIBS Eigen3::Eigen)
tagnav_module(math DEPENDS core)
tagnav_module(geo DEPENDS math PRIVATE_LIBS ${GeographicLib_LIBRARIES})
tagnav_module(site DEPENDS geo PUBLIC_LIBS nanoflann::nanoflann)
tagnav_module(io DEPENDS site geo PRIVATE_LIBS yaml-cpp)
tagnav_module(ranging DEPENDS io)
tagnav_module(sim DEPENDS io site geo PRIVATE_LIBS yaml-cpp)
tagnav_module(filter DEPENDS math)
tagnav_module(estimators DEPENDS filter ranging io site geo PUBLIC_LIBS yaml-cpp)
tagnav_module(eval DEPENDS estimators io geo sim)
tagnav_module(report DEPENDS eval estimators io geo PRIVATE_LIBS nlohmann_json::nlohmann_json)

# The report inlines plotly.js (npm package plotly.js-dist-min, installed into web/ by
# scripts/install-deps.sh) into the binary, so a report is one self-contained file.
set(TAGNAV_PLOTLY_JS "${PROJECT_SOURCE_DIR}/web/node_modules/plotly.js-dist-min/plotly.min.js")
if(NOT EXISTS "${TAGNAV_PLOTLY_JS}")
  message(FATAL_ERROR "plotly.js not found at ${TAGNAV_PLOTLY_JS}: run scripts/install-deps.sh")
endif()
target_compile_definitions(tagnav_report PRIVATE TAGNAV_PLOTLY_JS_PATH="${TAGNAV_PLOTLY_JS}")
set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/report/embedded_assets.cpp"
                            PROPERTIES OBJECT_DEPENDS "${TAGNAV_PLOTLY_JS}")
if(TARGET tagnav_geo AND GeographicLib_INCLUDE_DIRS)
  get_target_property(geo_type tagnav_geo TYPE)
  if(NOT geo_type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(tagnav_geo PRIVATE ${GeographicLib_INCLUDE_DIRS})
  endif()
endif()

add_library(tagnav INTERFACE)
target_link_libraries(tagnav INTERFACE tagnav_core tagnav_math tagnav_geo tagnav_site tagnav_io
                                       tagnav_ranging tagnav_sim tagnav_filter tagnav_estimators
                                       tagnav_eval tagnav_report yaml-cpp)
add_library(tagnav::tagnav ALIAS tagnav)
