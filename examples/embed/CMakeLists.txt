# Builds examples/embed against an INSTALLED pirfnav, as a user's project
# would (not part of the pirfnav build):
#   cmake --install BUILD --prefix P
#   cmake -S examples/embed -B embed-build -DCMAKE_PREFIX_PATH=P
#   cmake --build embed-build && embed-build/embed [FOLDER]
# Cross builds pass the same toolchain file as pirfnav's own build.
cmake_minimum_required(VERSION 3.22)
project(pirfnav_embed_example LANGUAGES CXX)

# CONFIG: pirfnav ships pirfnavConfig.cmake, there is no Find module. It
# finds pirfnav's own dependencies (OpenCV, libjpeg, ...) again.
find_package(pirfnav 0.1 CONFIG REQUIRED COMPONENTS pipeline port_file port_generated)

add_executable(embed main.cc)
# pirfnav::pipeline brings the core and the SIFT edge, and C++20 with them.
target_link_libraries(embed PRIVATE pirfnav::pipeline pirfnav::port_file pirfnav::port_generated)
