# `cmake --install`: public headers, every module library, the `tagnav` CLI (its install rule
# is in apps/tagnav/CMakeLists.txt) and a CMake package, so that another project can
#   find_package(tagnav 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE tagnav::tagnav)   # or tagnav::<module>
# (docs/python.md, "C++ package"). Included by the top-level CMakeLists.txt after src/: the
# modules are those tagnav_module() registered (global property TAGNAV_MODULES), so a module
# added to src/CMakeLists.txt is installed and exported without an edit here.
include(CMakePackageConfigHelpers)

set(TAGNAV_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/tagnav" CACHE STRING
    "Where the CMake package files (tagnavConfig.cmake ...) are installed, relative to the prefix")

get_property(tagnav_modules GLOBAL PROPERTY TAGNAV_MODULES)
set(tagnav_module_targets "")
foreach(module IN LISTS tagnav_modules)
  set_target_properties(tagnav_${module} PROPERTIES EXPORT_NAME ${module})
  list(APPEND tagnav_module_targets tagnav_${module})
endforeach()
# tagnav::tagnav is the whole library: every registered module, also one added after the
# explicit list in src/CMakeLists.txt was written.
target_link_libraries(tagnav INTERFACE ${tagnav_module_targets})
# The public headers use C++20 (concepts, std::span): a consumer gets the standard with them.
target_compile_features(tagnav INTERFACE cxx_std_20)
set_target_properties(tagnav_warnings PROPERTIES EXPORT_NAME warnings)
set_target_properties(tagnav_sanitize PROPERTIES EXPORT_NAME sanitize)

# The include directory comes from each module's $<INSTALL_INTERFACE:...> (src/CMakeLists.txt).
# tagnav_warnings / tagnav_sanitize are exported because the static libraries name them in
# their link interface ($<LINK_ONLY:...>); only tagnav::sanitize carries anything to a consumer
# (the -fsanitize link flags of an ASan build, which its objects need).
install(TARGETS ${tagnav_module_targets} tagnav tagnav_warnings tagnav_sanitize
        EXPORT tagnavTargets
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(DIRECTORY "${PROJECT_SOURCE_DIR}/include/tagnav" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
        FILES_MATCHING PATTERN "*.hpp")
install(EXPORT tagnavTargets NAMESPACE tagnav:: FILE tagnavTargets.cmake
        DESTINATION "${TAGNAV_INSTALL_CMAKEDIR}")

list(JOIN tagnav_modules ", " TAGNAV_EXPORTED_MODULES)
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/tagnavConfig.cmake.in"
                              "${PROJECT_BINARY_DIR}/package/tagnavConfig.cmake"
                              INSTALL_DESTINATION "${TAGNAV_INSTALL_CMAKEDIR}")
# 0.x: a minor version may break the API, so only the same minor version is compatible.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/package/tagnavConfigVersion.cmake"
                                 VERSION "${PROJECT_VERSION}" COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/package/tagnavConfig.cmake"
              "${PROJECT_BINARY_DIR}/package/tagnavConfigVersion.cmake"
              "${PROJECT_SOURCE_DIR}/cmake/TagnavGeographicLib.cmake"
        DESTINATION "${TAGNAV_INSTALL_CMAKEDIR}")
