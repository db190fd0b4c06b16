find_package(GTest REQUIRED)
include(GoogleTest)

foreach(name robot_model kinematics inverse_kinematics collision trajectory_check ipopt_linear_solver ipopt_clock trajopt
             rrt_connect)
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE vgc_core GTest::gtest_main)
  target_compile_definitions(test_${name} PRIVATE VGC_DATA_DIR="${VGC_DATA_DIR}" VGC_SHARED_DIR="${VGC_SHARED_DIR}")
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60)
endforeach()
# The linear solver's factors are checked against SuiteSparse's own LDL.
target_include_directories(test_ipopt_linear_solver PRIVATE ${SUITESPARSE_INCLUDE_DIR})
