# The controller loop of examples/embedded_controller through flexarm's C interface, compiled
# as C99 (docs/embedded.md, Sec. 5):
#   cmake -S examples/c_controller -B build-c-example -DCMAKE_PREFIX_PATH=/opt/flexarm
#   cmake --build build-c-example && build-c-example/c_controller [--csv FILE]
cmake_minimum_required(VERSION 3.16...3.31)
# flexarm::c is a static C++ library: CXX is enabled only so that CMake links the C program with
# the C++ standard library; no C++ is compiled here.
project(flexarm_c_controller VERSION 0.1.0 LANGUAGES C CXX)

find_package(flexarm 0.1 CONFIG REQUIRED)

add_executable(c_controller main.c)
set_target_properties(c_controller PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                              C_EXTENSIONS OFF)
target_link_libraries(c_controller PRIVATE flexarm::c)
if(NOT MSVC)
  target_compile_options(c_controller PRIVATE -Wall -Wextra -pedantic)
  target_link_libraries(c_controller PRIVATE m)
endif()
