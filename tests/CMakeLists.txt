# One test file per header, mirroring server/; one line per test.
include(GoogleTest)

# stance_add_test(<name> <source> <libs...>): a GoogleTest executable registered with ctest.
function(stance_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main stance_test_support)
  target_compile_definitions(${name} PRIVATE STANCE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_library(stance_test_support INTERFACE)
target_include_directories(stance_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(unit/kinematics)
add_subdirectory(unit/figure)
add_subdirectory(unit/solver)
add_subdirectory(unit/behavior)

# The programs are tests too, failure paths included.
add_test(NAME demo.reaches_with_feet_planted COMMAND stance-demo)
set_tests_properties(demo.reaches_with_feet_planted PROPERTIES
  PASS_REGULAR_EXPRESSION "status converged")
add_test(NAME demo.bfgs_reaches_with_feet_planted COMMAND stance-demo --method bfgs)
set_tests_properties(demo.bfgs_reaches_with_feet_planted PROPERTIES
  PASS_REGULAR_EXPRESSION "status converged")
add_test(NAME demo.female_figure COMMAND stance-demo --sex female --stature 1.62 --mass 58)
set_tests_properties(demo.female_figure PROPERTIES PASS_REGULAR_EXPRESSION "total mass 58.00 kg")
add_test(NAME demo.rejects_a_missing_figure_file COMMAND stance-demo --figure /nonexistent.json)
set_tests_properties(demo.rejects_a_missing_figure_file PROPERTIES
  PASS_REGULAR_EXPRESSION "stance-demo: .*cannot open")
add_test(NAME demo.rejects_an_impossible_stature COMMAND stance-demo --stature 7)
set_tests_properties(demo.rejects_an_impossible_stature PROPERTIES
  PASS_REGULAR_EXPRESSION "stature_m: must be between")
if(STANCE_BUILD_BENCH)
  # Benchmarks run briefly so they cannot rot; their timings are read from scripts/bench.sh.
  add_test(NAME bench.kinematics_runs COMMAND stance_bench_kinematics --benchmark_min_time=0.01)
  add_test(NAME bench.solver_runs COMMAND stance_bench_solver --benchmark_min_time=0.01)
  add_test(NAME bench.behavior_runs COMMAND stance_bench_behavior --benchmark_min_time=0.01)
endif()
