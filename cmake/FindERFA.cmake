# ERFA (Debian liberfa-dev) ships a pkg-config file, no CMake config; this
# module finds the library (with pkg-config's hints when pkg-config exists)
# and exposes it as the imported target ERFA::erfa.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(PC_ERFA QUIET erfa)
endif()
find_path(ERFA_INCLUDE_DIR erfa.h HINTS ${PC_ERFA_INCLUDE_DIRS})
find_library(ERFA_LIBRARY NAMES erfa HINTS ${PC_ERFA_LIBRARY_DIRS})
set(ERFA_VERSION ${PC_ERFA_VERSION})
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(ERFA REQUIRED_VARS ERFA_LIBRARY ERFA_INCLUDE_DIR
                                  VERSION_VAR ERFA_VERSION)
if(ERFA_FOUND AND NOT TARGET ERFA::erfa)
  add_library(ERFA::erfa UNKNOWN IMPORTED)
  set_target_properties(ERFA::erfa PROPERTIES
    IMPORTED_LOCATION "${ERFA_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${ERFA_INCLUDE_DIR}")
  # ERFA calls libm.
  find_library(ERFA_M_LIBRARY m)
  if(ERFA_M_LIBRARY)
    set_property(TARGET ERFA::erfa APPEND PROPERTY INTERFACE_LINK_LIBRARIES "${ERFA_M_LIBRARY}")
  endif()
endif()
mark_as_advanced(ERFA_INCLUDE_DIR ERFA_LIBRARY ERFA_M_LIBRARY)
