# Real-kernel test: the V4L2 backend against the vivid driver of Debian's
# stock kernel, booted under qemu-system-x86_64 (run-vivid-test.sh). The
# capture test runs as the guest's only program, so it is linked
# statically: built from the backends' object files (the libraries'
# imported codec targets are shared objects) plus the static codecs.
if(CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  message(STATUS "port_v4l2.vivid needs a native x86-64 build; not added")
  return()
endif()
if(PIRFNAV_SANITIZE)
  # Not a label: the target itself cannot be built, since the sanitizer
  # runtimes do not support -static (the guest has no shared libraries).
  message(STATUS "port_v4l2.vivid not added: its guest program is linked -static, "
                 "which ASan/UBSan (PIRFNAV_SANITIZE) do not support")
  return()
endif()
find_library(PIRFNAV_JPEG_STATIC NAMES libjpeg.a)
find_library(PIRFNAV_PNG_STATIC NAMES libpng16.a libpng.a)
find_library(PIRFNAV_Z_STATIC NAMES libz.a)
if(NOT PIRFNAV_JPEG_STATIC OR NOT PIRFNAV_PNG_STATIC OR NOT PIRFNAV_Z_STATIC)
  message(WARNING "port_v4l2.vivid not added: static libjpeg/libpng/libz not found")
  return()
endif()

add_executable(pirfnav-vivid-capture
  vivid_capture.cc
  $<TARGET_OBJECTS:pirfnav_port_v4l2>
  $<TARGET_OBJECTS:pirfnav_port_file>
  $<TARGET_OBJECTS:pirfnav_core>
)
target_include_directories(pirfnav-vivid-capture PRIVATE
  ${PROJECT_SOURCE_DIR}/lib ${PROJECT_SOURCE_DIR}/port
  ${PROJECT_SOURCE_DIR}/port/file ${PROJECT_SOURCE_DIR}/port/v4l2)
target_compile_options(pirfnav-vivid-capture PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
target_link_options(pirfnav-vivid-capture PRIVATE -static)
target_link_libraries(pirfnav-vivid-capture PRIVATE
  ${PIRFNAV_JPEG_STATIC} ${PIRFNAV_PNG_STATIC} ${PIRFNAV_Z_STATIC} m)

add_test(NAME port_v4l2.vivid
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vivid-test.sh
          $<TARGET_FILE:pirfnav-vivid-capture> ${CMAKE_CURRENT_BINARY_DIR}/cache)
# 77: qemu-system-x86_64 missing. The guest renders in software: allow
# minutes, not seconds.
set_tests_properties(port_v4l2.vivid PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
