cmake_minimum_required(VERSION 3.16...3.31)
project(flexarm VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Flexible robot manipulator modelling, simulation and vibration control")

# Options default to on only when flexarm is the top-level project, so that a parent
# project using add_subdirectory() gets just the library.
option(FLEXARM_BUILD_TESTS "Build the GoogleTest unit tests" ${PROJECT_IS_TOP_LEVEL})
option(FLEXARM_BUILD_PYTHON "Build the pybind11 module flexarm._core" OFF)
option(FLEXARM_INSTALL "Generate install rules and the CMake package" ${PROJECT_IS_TOP_LEVEL})
option(FLEXARM_RUNTIME_EXCEPTIONS
       "Build flexarm::runtime with exceptions (OFF: -fno-exceptions, errors go to a handler)" ON)
option(FLEXARM_BUILD_BENCH "Build the benchmarks under bench/ as part of all" OFF)
if(SKBUILD)
  set(FLEXARM_BUILD_PYTHON ON)
endif()

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()

# SUNDIALS CVODE, the optional second plant integrator (target flexarm::cvode): on by default
# when SUNDIALS >= 6 is found (Debian: libsundials-dev). FLEXARM_HAS_CVODE_VALUE feeds
# flexarm/config.hpp (configured in cpp/CMakeLists.txt).
set(_flexarm_sundials_found OFF)
if(TARGET SUNDIALS::cvode)
  set(_flexarm_sundials_found ON)  # provided by a parent project
else()
  find_package(SUNDIALS 6 CONFIG QUIET
               COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
  if(SUNDIALS_FOUND)
    set(_flexarm_sundials_found ON)
  endif()
endif()
option(FLEXARM_WITH_CVODE "Build the SUNDIALS CVODE integrator (flexarm::cvode)"
       ${_flexarm_sundials_found})
if(FLEXARM_WITH_CVODE AND NOT _flexarm_sundials_found)
  message(FATAL_ERROR "FLEXARM_WITH_CVODE is ON but SUNDIALS >= 6 (cvode, nvecserial, "
          "sunmatrixdense, sunlinsoldense) was not found: install it (Debian: apt-get install "
          "libsundials-dev), point SUNDIALS_DIR at its CMake package, or set "
          "-DFLEXARM_WITH_CVODE=OFF")
endif()
if(FLEXARM_WITH_CVODE)
  set(FLEXARM_HAS_CVODE_VALUE 1)
  message(STATUS "flexarm: SUNDIALS ${SUNDIALS_VERSION} CVODE integrator enabled")
else()
  set(FLEXARM_HAS_CVODE_VALUE 0)
  message(STATUS "flexarm: SUNDIALS CVODE integrator disabled")
endif()

include(cmake/FlexarmWarnings.cmake)
# No multiply-add fused by the compiler in flexarm's own code: where the target has FMA (aarch64,
# -march=native) GCC would otherwise fuse some of the step's products and sums and not others,
# and the portable and AVX2 step kernels would no longer give the same bits (step_kernel.hpp).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-ffp-contract=off)
endif()
add_subdirectory(cpp)

if(FLEXARM_BUILD_PYTHON)
  add_subdirectory(python/bindings)
endif()

if(FLEXARM_INSTALL)
  include(cmake/FlexarmInstall.cmake)
endif()

if(FLEXARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

# The benchmarks are excluded from `all` unless FLEXARM_BUILD_BENCH (bench/CMakeLists.txt), so
# adding them costs a plain build nothing; `make bench` builds them in the tree `make test` uses.
if(PROJECT_IS_TOP_LEVEL OR FLEXARM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
