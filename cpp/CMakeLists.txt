if(NOT DEFINED FLEXARM_HAS_CVODE_VALUE)
  set(FLEXARM_HAS_CVODE_VALUE 0)
endif()
configure_file(include/flexarm/config.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/include/flexarm/config.hpp @ONLY)

add_library(flexarm_core STATIC
  src/core/error.cpp
  src/model/beam.cpp
  src/model/mode_shapes.cpp
  src/model/amm_model.cpp
  src/sim/rk4.cpp
  src/sim/simulate.cpp
  src/control/delay_line.cpp
  src/control/controllers.cpp
)
add_library(flexarm::core ALIAS flexarm_core)
set_target_properties(flexarm_core PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME core)
target_compile_features(flexarm_core PUBLIC cxx_std_17)
target_include_directories(flexarm_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(flexarm_core PUBLIC Eigen3::Eigen)
flexarm_set_warnings(flexarm_core)
