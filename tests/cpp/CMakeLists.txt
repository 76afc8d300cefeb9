find_package(GTest 1.10 CONFIG REQUIRED)
include(GoogleTest)

# flexarm_add_test(<name> [extra libraries...]): one GoogleTest executable per header under
# test, from test_<name>.cpp, linked only against flexarm:: targets.
function(flexarm_add_test name)
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE flexarm::core GTest::gtest_main ${ARGN})
  flexarm_set_warnings(test_${name})
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60)
endfunction()

flexarm_add_test(mode_shapes)
flexarm_add_test(amm_model)
flexarm_add_test(rk4)
flexarm_add_test(controllers)
flexarm_add_test(simulate)
