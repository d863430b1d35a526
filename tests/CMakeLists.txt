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
