# Google Benchmark programs; scripts/bench.sh runs them and writes BENCHMARKS.md.
add_executable(stance_bench_kinematics bench_kinematics.cpp)
target_link_libraries(stance_bench_kinematics PRIVATE stance_behavior stance_figure benchmark::benchmark)
add_executable(stance_bench_solver bench_solver.cpp)
target_link_libraries(stance_bench_solver PRIVATE stance_behavior stance_figure benchmark::benchmark)
add_executable(stance_bench_behavior bench_behavior.cpp)
target_link_libraries(stance_bench_behavior PRIVATE stance_behavior stance_figure benchmark::benchmark)
