find_package(GTest 1.10 CONFIG REQUIRED)
include(GoogleTest)

# The test programs are compiled at -O1 instead of the build type's -O3 (Release): they check
# results and are not timed (bench/ times), and most of their compile time is Eigen and
# GoogleTest templates that -O3 optimises hard. What they test, the flexarm:: libraries, keeps
# the build type's flags, -ffp-contract=off included (top-level CMakeLists.txt), and without
# -ffast-math the optimisation level does not change a result. That holds for the fast path's
# private kernels too, which test_step_kernel and test_signals compile into themselves: the
# library's own compiled copies are held to the same bits through simulate() in those tests.
function(flexarm_test_optimization target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
  endif()
endfunction()

# flexarm_add_test(<name> [NO_PCH] [extra libraries...]): one GoogleTest executable per header
# under test, from test_<name>.cpp, linked only against flexarm:: targets. The tests share one
# precompiled header of Eigen and GoogleTest (made by the first of them): parsing the two takes
# about 3.5 s per test, more than many tests take to compile. NO_PCH for a test that must
# define something before Eigen (EIGEN_RUNTIME_NO_MALLOC).
function(flexarm_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "NO_PCH" "" "")
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE flexarm::core GTest::gtest_main
                                             ${arg_UNPARSED_ARGUMENTS})
  flexarm_set_warnings(test_${name})
  flexarm_test_optimization(test_${name})
  if(NOT arg_NO_PCH)
    get_property(owner GLOBAL PROPERTY FLEXARM_TEST_PCH_OWNER)
    if(owner)
      target_precompile_headers(test_${name} REUSE_FROM ${owner})
    else()
      target_precompile_headers(test_${name} PRIVATE <Eigen/Dense> <gtest/gtest.h>)
      set_property(GLOBAL PROPERTY FLEXARM_TEST_PCH_OWNER test_${name})
    endif()
  endif()
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60)
endfunction()

flexarm_add_test(mode_shapes)
flexarm_add_test(amm_model)
flexarm_add_test(rk4)
flexarm_add_test(controllers)
flexarm_add_test(simulate)
flexarm_add_test(batch)
flexarm_add_test(batch_metrics)
flexarm_add_test(plant)
flexarm_add_test(signals)
flexarm_add_test(riccati)
# test_riccati also tests the private linear algebra of cpp/src/linalg/ (in flexarm::core).
target_include_directories(test_riccati PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
flexarm_add_test(exact_beam)
flexarm_add_test(nonlinear_model)
flexarm_add_test(rk4_stability)
target_include_directories(test_rk4_stability PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
# test_signals checks the loop's private noise generator (cpp/src/sim/loop_internal.hpp).
target_include_directories(test_signals PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
# test_step_kernel checks the fast path's private kernel (cpp/src/sim/step_kernel.hpp).
flexarm_add_test(step_kernel)
target_include_directories(test_step_kernel PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
flexarm_add_test(cvode_integrator)
flexarm_add_test(quasi_polynomial)
flexarm_add_test(delay_stability)
flexarm_add_test(sampled_delay_loop)
flexarm_add_test(stability_chart)
flexarm_add_test(limits)
flexarm_add_test(runtime_controllers)
flexarm_add_test(plant_step)
flexarm_add_test(flexarm_c flexarm::c)
flexarm_add_test(input_shaper)
flexarm_add_test(runtime_input_shaper flexarm::c)
flexarm_add_test(reference_profile)
flexarm_add_test(kalman NO_PCH flexarm::c)
flexarm_add_test(luenberger)
flexarm_add_test(observer_feedback)
flexarm_add_test(vector_loop flexarm::c)
include(embedded.cmake)
