// The solver scenarios of issue #2, for both methods: the warm-started drag step and the cold
// reach. Each reports the median and p99 of per-solve wall time (us), iterations, accuracy and
// heap allocations per solve as counters; scripts/bench.sh turns them into BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "scenarios.hpp"

namespace stance::bench {
namespace {

struct Stats {
  std::vector<double> micros;
  std::vector<int> iterations;
  double max_position_error = 0.0;
  double max_angle_error = 0.0;
  long solves = 0;
  long converged = 0;
  long allocations = 0;

  void add(const SolveResult& r, double us) {
    micros.push_back(us);
    iterations.push_back(r.iterations);
    ++solves;
    converged += r.status == SolveStatus::kConverged ? 1 : 0;
    for (const ConstraintReport& c : r.constraints) {
      max_position_error = std::max(max_position_error, c.position_error);
      max_angle_error = std::max(max_angle_error, c.angle_error);
    }
  }
  void report(benchmark::State& state) const {
    std::vector<double> its(iterations.begin(), iterations.end());
    state.counters["median_us"] = quantile(micros, 0.5);
    state.counters["p99_us"] = quantile(micros, 0.99);
    state.counters["max_us"] = quantile(micros, 1.0);
    state.counters["median_iterations"] = quantile(its, 0.5);
    state.counters["max_iterations"] = quantile(its, 1.0);
    state.counters["converged_fraction"] =
        static_cast<double>(converged) / static_cast<double>(solves);
    state.counters["max_position_error_mm"] = max_position_error * 1e3;
    state.counters["max_angle_error_deg"] = max_angle_error * 180.0 / M_PI;
    state.counters["allocs_per_solve"] =
        static_cast<double>(allocations) / static_cast<double>(solves);
  }
};

double elapsed_us(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

// Right hand goal moving 0.30 m forward and 0.20 m down in 100 warm-started steps.
void BM_DragStep(benchmark::State& state) {
  const Model& model = human();
  const auto method = static_cast<SolverMethod>(state.range(0));
  const Data rest(model);
  Data data(model);
  std::vector<Constraint> cs = standing_with_hand(model, data);
  const Vec3 start = cs.back().target_position;
  const SolverOptions options = drag_options(method);
  SolverWorkspace ws(model);
  SolveResult result;
  solve(model, data, cs, options, ws, result);  // grow buffers once
  Stats stats;
  stats.micros.reserve(1 << 20);
  stats.iterations.reserve(1 << 20);
  constexpr int kSteps = 100;
  for (auto _ : state) {
    state.PauseTiming();
    data.q = rest.q;
    forward_kinematics(model, data);
    state.ResumeTiming();
    for (int step = 1; step <= kSteps; ++step) {
      cs.back().target_position = start + Vec3(0.0, -0.20, 0.30) * (step / double(kSteps));
      const long a0 = g_allocations.load();
      const auto t0 = std::chrono::steady_clock::now();
      solve(model, data, cs, options, ws, result);
      const double us = elapsed_us(t0);
      stats.allocations += g_allocations.load() - a0;
      if (stats.micros.size() < stats.micros.capacity()) stats.add(result, us);
    }
  }
  state.SetItemsProcessed(state.iterations() * kSteps);
  stats.report(state);
}
BENCHMARK(BM_DragStep)
    ->Arg(static_cast<int>(SolverMethod::kLevenbergMarquardt))
    ->Arg(static_cast<int>(SolverMethod::kBfgs))
    ->ArgName("method")
    ->Unit(benchmark::kMicrosecond);

// From the rest posture, the right hand to a point 0.5 m in front of the chest at shoulder height.
void BM_ColdReach(benchmark::State& state) {
  const Model& model = human();
  const auto method = static_cast<SolverMethod>(state.range(0));
  const Data rest(model);
  Data data(model);
  std::vector<Constraint> cs = standing_with_hand(model, data);
  const Vec3 chest = site_pose(model, rest, model.site_id("chest")).p;
  const double shoulder_height = rest.p_WJ[model.joint_id("shoulder_right")].y();
  cs.back().target_position = Vec3(-0.15, shoulder_height, chest.z() + 0.5);
  SolverOptions options = drag_options(method);
  options.max_iterations = 1000;
  SolverWorkspace ws(model);
  SolveResult result;
  solve(model, data, cs, options, ws, result);
  Stats stats;
  stats.micros.reserve(1 << 20);
  stats.iterations.reserve(1 << 20);
  for (auto _ : state) {
    state.PauseTiming();
    data.q = rest.q;
    forward_kinematics(model, data);
    state.ResumeTiming();
    const long a0 = g_allocations.load();
    const auto t0 = std::chrono::steady_clock::now();
    solve(model, data, cs, options, ws, result);
    const double us = elapsed_us(t0);
    stats.allocations += g_allocations.load() - a0;
    if (stats.micros.size() < stats.micros.capacity()) stats.add(result, us);
  }
  stats.report(state);
}
BENCHMARK(BM_ColdReach)
    ->Arg(static_cast<int>(SolverMethod::kLevenbergMarquardt))
    ->Arg(static_cast<int>(SolverMethod::kBfgs))
    ->ArgName("method")
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace stance::bench

BENCHMARK_MAIN();
