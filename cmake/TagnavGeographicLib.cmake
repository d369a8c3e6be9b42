# Gives GeographicLib one imported target, GeographicLib::GeographicLib, whatever found it:
# upstream's config file defines the target itself; Debian 12 ships only a find-module
# (/usr/share/cmake/geographiclib/FindGeographicLib.cmake) that sets GeographicLib_LIBRARIES
# (a full path) and GeographicLib_INCLUDE_DIRS. Used by the build (CMakeLists.txt) and by the
# installed package (tagnavConfig.cmake), so an exported tagnav::geo links a target name rather
# than the path of this machine's library. Expects find_package(GeographicLib) to have run.
if(NOT TARGET GeographicLib::GeographicLib AND GeographicLib_LIBRARIES)
  list(GET GeographicLib_LIBRARIES 0 _tagnav_geographiclib_first)
  if(TARGET "${_tagnav_geographiclib_first}")
    add_library(GeographicLib::GeographicLib INTERFACE IMPORTED)
    set_target_properties(GeographicLib::GeographicLib PROPERTIES
                          INTERFACE_LINK_LIBRARIES "${GeographicLib_LIBRARIES}")
  else()
    add_library(GeographicLib::GeographicLib UNKNOWN IMPORTED)
    set_target_properties(GeographicLib::GeographicLib PROPERTIES
                          IMPORTED_LOCATION "${_tagnav_geographiclib_first}")
    if(GeographicLib_INCLUDE_DIRS)
      set_target_properties(GeographicLib::GeographicLib PROPERTIES
                            INTERFACE_INCLUDE_DIRECTORIES "${GeographicLib_INCLUDE_DIRS}")
    endif()
  endif()
  unset(_tagnav_geographiclib_first)
endif()
if(TARGET GeographicLib::GeographicLib)
  # src/CMakeLists.txt links ${GeographicLib_LIBRARIES}: make that the target.
  set(GeographicLib_LIBRARIES GeographicLib::GeographicLib)
endif()
