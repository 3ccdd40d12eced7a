# OpenCV: only core + features2d. Debian's OpenCVConfig.cmake needs the full
# libopencv-dev (all 19 modules); with just the two -dev packages, and for
# the arm64 multiarch install, find the headers and libraries directly.
find_path(OPENCV_INCLUDE_DIR opencv2/features2d.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(OPENCV_CORE_LIB NAMES opencv_core libopencv_core.so.406 REQUIRED)
find_library(OPENCV_FEATURES2D_LIB NAMES opencv_features2d libopencv_features2d.so.406 REQUIRED)
add_library(pirfnav_opencv INTERFACE)
target_include_directories(pirfnav_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
target_link_libraries(pirfnav_opencv INTERFACE ${OPENCV_FEATURES2D_LIB} ${OPENCV_CORE_LIB})

# Image decoders for the file port: libjpeg-turbo's libjpeg API (its memory
# manager can be taken over, so decoding allocates nothing per frame) and
# libpng. TurboJPEG only for the tests and fuzz seed writers, which make
# their JPEGs with tjCompress2.
pkg_check_modules(JPEG REQUIRED IMPORTED_TARGET libjpeg)
if(PIRFNAV_BUILD_TESTS OR PIRFNAV_FUZZ)
  pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
endif()
find_package(PNG REQUIRED)
