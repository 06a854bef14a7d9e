# Finds Recast/Detour as packaged by Debian (librecast-dev), which ships no CMake config.
# Defines imported targets Recast::Recast and Recast::Detour.
find_path(Recast_INCLUDE_DIR Recast.h PATH_SUFFIXES recastnavigation recast)
find_library(Recast_LIBRARY NAMES Recast)
find_library(Detour_LIBRARY NAMES Detour)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(Recast REQUIRED_VARS Recast_LIBRARY Detour_LIBRARY Recast_INCLUDE_DIR)
if(Recast_FOUND)
  if(NOT TARGET Recast::Recast)
    add_library(Recast::Recast UNKNOWN IMPORTED)
    set_target_properties(Recast::Recast PROPERTIES IMPORTED_LOCATION "${Recast_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${Recast_INCLUDE_DIR}")
  endif()
  if(NOT TARGET Recast::Detour)
    add_library(Recast::Detour UNKNOWN IMPORTED)
    set_target_properties(Recast::Detour PROPERTIES IMPORTED_LOCATION "${Detour_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${Recast_INCLUDE_DIR}")
  endif()
endif()
mark_as_advanced(Recast_INCLUDE_DIR Recast_LIBRARY Detour_LIBRARY)
