# Real-pipeline test: the libcamera backend on libcamera's vimc pipeline
# handler and the kernel's vimc driver (built from Debian's kernel source:
# Debian's kernel leaves it out), in Debian's stock kernel booted under
# qemu-system-x86_64 (run-vimc-test.sh). The capture test is linked as
# usual (libcamera has no static library); the initramfs carries its
# shared libraries and the vimc IPA.
if(CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  message(STATUS "port_libcamera.vimc needs a native x86-64 build; not added")
  return()
endif()

add_executable(pirfnav-vimc-capture vimc_capture.cc)
target_include_directories(pirfnav-vimc-capture PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(pirfnav-vimc-capture PRIVATE pirfnav_port_libcamera)
# With exceptions: alloc_count.h's operator new throws std::bad_alloc.
target_compile_options(pirfnav-vimc-capture PRIVATE ${PIRFNAV_WARNINGS})
pirfnav_counting_allocator(pirfnav-vimc-capture)  # tests/CMakeLists.txt

# Then the onboard app on the same camera, when it is built (it is, unless
# apps are off).
set(app "")
if(TARGET pirfnav-onboard)
  set(app $<TARGET_FILE:pirfnav-onboard>)
endif()
add_test(NAME port_libcamera.vimc
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-vimc-test.sh
          $<TARGET_FILE:pirfnav-vimc-capture> ${CMAKE_CURRENT_BINARY_DIR}/cache ${app})
# 77: qemu, busybox-static, libcamera-ipa or the module build's tools
# missing. The first run fetches ~225 MB of kernel packages and builds the
# module (~90 s in all here); later runs boot only (~25 s, ~15 s of it the
# app's 4 frames).
# no-sanitizer: an ASan/UBSan build of the capture program passes in the
# guest with no finding, but exits 1 on LeakSanitizer's report of the
# loader's dlopen lists, which the suppressions (by function name,
# tests/lsan_loader_suppression.cc) cannot match there: the guest has no
# symbolizer.
set_tests_properties(port_libcamera.vimc PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS no-sanitizer)
