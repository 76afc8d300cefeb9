cmake_minimum_required(VERSION 3.16...3.31)
project(flexarm VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Flexible robot manipulator modelling, simulation and vibration control")

# Options default to on only when flexarm is the top-level project, so that a parent
# project using add_subdirectory() gets just the library.
option(FLEXARM_BUILD_TESTS "Build the GoogleTest unit tests" ${PROJECT_IS_TOP_LEVEL})
option(FLEXARM_BUILD_PYTHON "Build the pybind11 module flexarm._core" OFF)
option(FLEXARM_INSTALL "Generate install rules and the CMake package" ${PROJECT_IS_TOP_LEVEL})
if(SKBUILD)
  set(FLEXARM_BUILD_PYTHON ON)
endif()

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()

include(cmake/FlexarmWarnings.cmake)
add_subdirectory(cpp)

if(FLEXARM_BUILD_PYTHON)
  add_subdirectory(python/bindings)
endif()

if(FLEXARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
