# One test file per header, mirroring server/; one line per test.
include(GoogleTest)

# stance_add_test(<name> <source> <libs...>): a GoogleTest executable registered with ctest.
function(stance_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main stance_test_support
                        stance_io_build_flags)
  target_compile_definitions(${name} PRIVATE STANCE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# The tests' WebSocket and HTTP client (support/ws_client.hpp), compiled once: Beast's templates
# instantiated in every test that talks to a server made those tests the build's slowest files.
add_library(stance_test_ws STATIC support/ws_client.cpp)
target_include_directories(stance_test_ws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stance_test_ws PUBLIC stance_build_flags nlohmann_json::nlohmann_json
                      PRIVATE Boost::headers Threads::Threads stance_io_build_flags)

add_library(stance_test_support INTERFACE)
target_include_directories(stance_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stance_test_support INTERFACE stance_test_ws)

add_subdirectory(unit/kinematics)
add_subdirectory(unit/figure)
add_subdirectory(unit/solver)
add_subdirectory(unit/behavior)
add_subdirectory(unit/timeline)
add_subdirectory(unit/export)
add_subdirectory(integration/net)
add_subdirectory(unit/scene)
add_subdirectory(unit/load)
add_subdirectory(integration/server)
add_subdirectory(reliability)

# The programs are tests too, failure paths included. The reaches show what the solve reaches,
# not how fast (a benchmark's job): a cap no sanitizer build on a slow host reaches (BFGS took
# 58 ms of the default 50 ms under ASan on a slowed host).
add_test(NAME demo.reaches_with_feet_planted COMMAND stance-demo --max-seconds 10)
set_tests_properties(demo.reaches_with_feet_planted PROPERTIES
  PASS_REGULAR_EXPRESSION "status converged")
add_test(NAME demo.bfgs_reaches_with_feet_planted COMMAND stance-demo --method bfgs --max-seconds 10)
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
add_test(NAME demo.rejects_a_zero_time_cap COMMAND stance-demo --max-seconds 0)
set_tests_properties(demo.rejects_a_zero_time_cap PROPERTIES
  PASS_REGULAR_EXPRESSION "--max-seconds: Value 0 not in range")
# The load tester against a server it starts (clients/load), and its failure paths.
add_test(NAME load.smoke COMMAND ${PROJECT_SOURCE_DIR}/clients/load/run_smoke.sh
         $<TARGET_FILE:stance-server> $<TARGET_FILE:stance-load>)
add_test(NAME load.rejects_a_bad_rate COMMAND stance-load --rate 0)
set_tests_properties(load.rejects_a_bad_rate PROPERTIES PASS_REGULAR_EXPRESSION "--rate: must be")
add_test(NAME load.reports_an_unreachable_server COMMAND stance-load --url ws://127.0.0.1:1/ws -d 1)
set_tests_properties(load.reports_an_unreachable_server PROPERTIES
  PASS_REGULAR_EXPRESSION "stance-load: connecting to ws://127.0.0.1:1/ws: connect: ")
add_test(NAME load.floor_rejects_a_missing_cpu COMMAND stance-loopback-floor --echo-core 4096)
set_tests_properties(load.floor_rejects_a_missing_cpu PROPERTIES
  PASS_REGULAR_EXPRESSION "stance-loopback-floor: --echo-core: no CPU 4096 on this machine")
# The A/B script of the 100-scene scenario refuses builds without its two programs (a real run
# takes minutes: scripts/ab-scenes100.sh is run by hand).
add_test(NAME scripts.ab_refuses_a_build_without_its_programs
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/ab-scenes100.sh /nonexistent-a /nonexistent-b 1)
set_tests_properties(scripts.ab_refuses_a_build_without_its_programs PROPERTIES
  PASS_REGULAR_EXPRESSION "ab-scenes100: /nonexistent-a has no server/stance-server")
# The container image builds as the run command does (no Docker engine here: its files are checked).
add_test(NAME docker.image_builds_as_run_does
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tests/docker/check_image.py ${PROJECT_SOURCE_DIR})
# Blender imports the exported BVH upright, facing forward, as solved (tests/blender; Blender comes
# with STANCE_DEPS=test scripts/install-deps.sh, so a test build without it fails here, loudly).
# It drives the server with the Python client, so it runs on Debian's Python, where
# python3-websocket is installed (as scripts/test-python.sh does), not a python3 earlier on PATH.
find_program(STANCE_BLENDER blender)
find_program(STANCE_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT STANCE_DEBIAN_PYTHON)
  set(STANCE_DEBIAN_PYTHON python3)
endif()
if(STANCE_BLENDER)
  add_test(NAME blender.imports_bvh_upright_facing_front_as_solved
           COMMAND ${STANCE_DEBIAN_PYTHON} ${PROJECT_SOURCE_DIR}/tests/blender/check_bvh_import.py
                   $<TARGET_FILE:stance-server> ${STANCE_BLENDER})
else()
  add_test(NAME blender.imports_bvh_upright_facing_front_as_solved
           COMMAND ${CMAKE_COMMAND} -E echo "blender not found: STANCE_DEPS=test scripts/install-deps.sh")
  set_tests_properties(blender.imports_bvh_upright_facing_front_as_solved PROPERTIES
    FAIL_REGULAR_EXPRESSION "blender not found")
  message(WARNING "blender not found: the BVH import test will fail "
                  "(STANCE_DEPS=test scripts/install-deps.sh installs it)")
endif()
if(STANCE_BUILD_BENCH)
  # Benchmarks run briefly so they cannot rot; their timings are read from scripts/bench.sh.
  add_test(NAME bench.kinematics_runs COMMAND stance_bench_kinematics --benchmark_min_time=0.01)
  add_test(NAME bench.solver_runs COMMAND stance_bench_solver --benchmark_min_time=0.01)
  add_test(NAME bench.behavior_runs COMMAND stance_bench_behavior --benchmark_min_time=0.01)
  add_test(NAME bench.timeline_runs COMMAND stance_bench_timeline --benchmark_min_time=0.01)
  add_test(NAME bench.scene_runs COMMAND stance_bench_scene --benchmark_min_time=0.01)
endif()
