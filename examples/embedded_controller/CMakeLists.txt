# A firmware-style controller loop on flexarm, as a separate project consuming the installed
# package (docs/embedded.md):
#   cmake --install <flexarm build> --prefix /opt/flexarm
#   cmake -S examples/embedded_controller -B build-example -DCMAKE_PREFIX_PATH=/opt/flexarm
#   cmake --build build-example && build-example/embedded_controller [--realtime] [--csv FILE]
cmake_minimum_required(VERSION 3.16...3.31)
project(flexarm_embedded_controller VERSION 0.1.0 LANGUAGES CXX)

find_package(flexarm 0.1 CONFIG REQUIRED)

add_executable(embedded_controller main.cpp)
# The loop itself uses flexarm::runtime only; flexarm::core (which links it) is for the
# start-up design (model, LQR gain, plant map) and the self-check against flexarm::simulate().
target_link_libraries(embedded_controller PRIVATE flexarm::core)
target_compile_features(embedded_controller PRIVATE cxx_std_17)
if(NOT MSVC)
  target_compile_options(embedded_controller PRIVATE -Wall -Wextra -Wpedantic -Wconversion)
endif()
