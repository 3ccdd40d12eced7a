# Install and export helpers (included by the top-level CMakeLists before
# lib/, port/ and apps/). Every library a user may link is exported as
# pirfnav::NAME into one export set, pirfnavTargets; cmake/PirfnavPackage.cmake
# (included after the subdirectories) writes the package files from it.
include(GNUInstallDirs)

# pirfnav_export_library(TARGET NAME [HEADERS DIR])
#   Names TARGET pirfnav::NAME in the build tree (ALIAS) and in the
#   installed package (EXPORT_NAME), installs it into the export set, and
#   with HEADERS installs DIR/pirfnav/**.h under include/ so that users keep
#   the in-tree include paths ("pirfnav/port/file_source.h").
function(pirfnav_export_library target name)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "HEADERS" "")
  add_library(pirfnav::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "SHARED_LIBRARY")
    # Bumped with the project's major version: an incompatible ABI gets a
    # new file name (libpirfnav_core.so.0 -> .so.1).
    set_target_properties(${target} PROPERTIES
      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  endif()
  install(TARGETS ${target} EXPORT pirfnavTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  if(arg_HEADERS)
    install(DIRECTORY ${arg_HEADERS}/pirfnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
            FILES_MATCHING PATTERN "*.h")
  endif()
  set_property(GLOBAL APPEND PROPERTY PIRFNAV_EXPORTED_TARGETS ${name})
  # For the pkg-config file: the libraries with a file, in link order
  # (users first, so appended in reverse of definition below).
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    get_property(libs GLOBAL PROPERTY PIRFNAV_PC_LIBS)
    set_property(GLOBAL PROPERTY PIRFNAV_PC_LIBS "-l${target}" ${libs})
  endif()
endfunction()

# Include directories of an exported target: its source folder in the build
# tree, include/ once installed.
function(pirfnav_public_includes target scope dir)
  target_include_directories(${target} ${scope}
    $<BUILD_INTERFACE:${dir}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endfunction()

# A private dependency of a static library still has to be linked by its
# users. In the build tree that is the dependency's own target; in the
# installed package it is pirfnav::<alias>, which pirfnavConfig.cmake
# defines after finding the dependency again on the user's machine (so no
# path from this machine ends up in the exported targets). Shared libraries
# carry their private dependencies themselves.
function(pirfnav_private_dependency target dep alias)
  target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:${dep}>)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "STATIC_LIBRARY")
    target_link_libraries(${target} INTERFACE $<INSTALL_INTERFACE:$<LINK_ONLY:pirfnav::${alias}>>)
  endif()
endfunction()
