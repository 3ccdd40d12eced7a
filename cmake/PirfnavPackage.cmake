# Package files for the exported targets (see cmake/PirfnavInstall.cmake):
#   lib/cmake/pirfnav/pirfnavTargets.cmake        the pirfnav:: targets
#   lib/cmake/pirfnav/pirfnavConfig.cmake         finds their dependencies
#   lib/cmake/pirfnav/pirfnavConfigVersion.cmake
#   lib/pkgconfig/pirfnav.pc                      the same for pkg-config
# All relocatable: paths are relative to where the files end up, so
# `cmake --install BUILD --prefix ANYWHERE` works without reconfiguring.
include(CMakePackageConfigHelpers)

set(PIRFNAV_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/pirfnav)
install(EXPORT pirfnavTargets NAMESPACE pirfnav:: FILE pirfnavTargets.cmake
        DESTINATION ${PIRFNAV_INSTALL_CMAKEDIR})

# What pirfnavConfig.cmake has to find again on the user's side. Static
# libraries carry their private dependencies (zlib, OpenCV, libjpeg,
# libpng, libcamera) to every user; shared ones do not.
if(BUILD_SHARED_LIBS)
  set(PIRFNAV_STATIC OFF)
else()
  set(PIRFNAV_STATIC ON)
endif()
# OpenCV has no usable package file with only core + features2d installed
# (cmake/Dependencies.cmake): the config looks the libraries up by name
# again, by this build's file names too (arm64: libopencv_features2d.so.406).
get_filename_component(PIRFNAV_OPENCV_CORE_NAME ${OPENCV_CORE_LIB} NAME)
get_filename_component(PIRFNAV_OPENCV_FEATURES2D_NAME ${OPENCV_FEATURES2D_LIB} NAME)
get_property(PIRFNAV_EXPORTED_TARGETS GLOBAL PROPERTY PIRFNAV_EXPORTED_TARGETS)
configure_package_config_file(
  ${CMAKE_CURRENT_LIST_DIR}/pirfnavConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pirfnavConfig.cmake
  INSTALL_DESTINATION ${PIRFNAV_INSTALL_CMAKEDIR})
# SameMajorVersion, not AnyNewerVersion: the headers expose class layouts
# and inline code (PirfNav, Config, the Budget sizes), so a new major version
# is a new API/ABI and must not satisfy find_package(pirfnav 1.x); within a
# major version newer releases stay compatible. (While at 0.x that promise
# is weak; bump the major version at the first incompatible change.)
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/pirfnavConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pirfnavConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/pirfnavConfigVersion.cmake
        DESTINATION ${PIRFNAV_INSTALL_CMAKEDIR})

# pkg-config: one module, pirfnav, with every library that was built.
# prefix is found from the .pc file's own folder (${pcfiledir}), so it is
# right for whatever --prefix the install was given.
set(PIRFNAV_PC_UP "")
string(REPLACE "/" ";" pc_parts "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
foreach(part IN LISTS pc_parts)
  string(APPEND PIRFNAV_PC_UP "/..")
endforeach()
get_property(pc_libs GLOBAL PROPERTY PIRFNAV_PC_LIBS)
list(JOIN pc_libs " " PIRFNAV_PC_LIBS)
# Dependencies with a .pc file go through Requires; OpenCV (no .pc without
# the full libopencv-dev) by the names of the files this build linked, not
# their paths (those are this machine's): -lNAME for libNAME.so / .a, and
# -l:FILE for a versioned file without a development link (arm64:
# libopencv_features2d.so.406), which the linker finds in its own
# directories, on the user's machine or sysroot. Eigen is none of them:
# no installed header includes it.
set(pc_requires "zlib libjpeg libpng")
if(PIRFNAV_WITH_LIBCAMERA)
  string(APPEND pc_requires " libcamera")
endif()
set(pc_opencv "")
foreach(lib IN ITEMS ${OPENCV_FEATURES2D_LIB} ${OPENCV_CORE_LIB})
  get_filename_component(file ${lib} NAME)
  if(file MATCHES "^lib(.+)\\.(so|a)$")
    list(APPEND pc_opencv "-l${CMAKE_MATCH_1}")
  else()
    list(APPEND pc_opencv "-l:${file}")
  endif()
endforeach()
list(JOIN pc_opencv " " pc_opencv)
if(PIRFNAV_STATIC)
  # `pkg-config --libs pirfnav` must link a static build without --static.
  set(PIRFNAV_PC_REQUIRES "${pc_requires}")
  set(PIRFNAV_PC_REQUIRES_PRIVATE "")
  set(PIRFNAV_PC_LIBS "${PIRFNAV_PC_LIBS} ${pc_opencv}")
  set(PIRFNAV_PC_LIBS_PRIVATE "")
else()
  set(PIRFNAV_PC_REQUIRES "")
  set(PIRFNAV_PC_REQUIRES_PRIVATE "${pc_requires}")
  set(PIRFNAV_PC_LIBS_PRIVATE "${pc_opencv}")
endif()
configure_file(${CMAKE_CURRENT_LIST_DIR}/pirfnav.pc.in
               ${CMAKE_CURRENT_BINARY_DIR}/pirfnav.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pirfnav.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
