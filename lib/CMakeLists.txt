# The core: frames -> features -> PIRFs -> map -> decision.
# Everything here but features/ is plain C++ with Eigen; features/ is the
# OpenCV edge.
add_library(pirfnav_core STATIC
  pirfnav/core/status.cc
  pirfnav/core/descriptor.cc
  pirfnav/core/arena.cc
)
target_include_directories(pirfnav_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pirfnav_core PUBLIC Eigen3::Eigen)
target_compile_options(pirfnav_core PRIVATE ${PIRFNAV_WARNINGS} ${PIRFNAV_NO_EXCEPTIONS})
