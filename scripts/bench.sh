#!/usr/bin/env bash
# Builds the benchmarks (Release, portable x86-64: no -march=native), runs each five times on one
# core and writes BENCHMARKS.md from the medians of their JSON output.
# Usage: scripts/bench.sh [--min-time SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
min_time=1
if [ "${1:-}" = "--min-time" ]; then min_time=$2; fi
# Five repetitions of each benchmark; the report takes their median, which a shared machine's
# passing load moves much less than a single run.
repetitions=5
./scripts/install-deps.sh
cmake -S . -B build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTANCE_BUILD_TESTS=OFF >/dev/null
cmake --build build-bench --target stance_bench_kinematics stance_bench_solver stance_bench_behavior \
  stance_bench_timeline stance_bench_scene
out=build-bench/results
mkdir -p "$out"
for b in kinematics solver behavior timeline scene; do
  # One core, as the targets say; taskset keeps the run from hopping between the two.
  taskset -c 0 "build-bench/bench/stance_bench_$b" --benchmark_min_time="$min_time" \
    --benchmark_repetitions="$repetitions" --benchmark_report_aggregates_only=true \
    --benchmark_format=json --benchmark_out="$out/$b.json" --benchmark_out_format=json >/dev/null
done
python3 scripts/benchmarks_md.py "$out/kinematics.json" "$out/solver.json" "$out/behavior.json" \
  "$out/timeline.json" "$out/scene.json"
echo "wrote BENCHMARKS.md"
