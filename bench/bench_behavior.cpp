// Issue #3: one manipulation step on the default figure with all default behaviours (feet,
// balance, pelvis hold), warm-started, for both balance methods: per-step wall time (median, p99)
// and the balance loop's outer iterations (median, max). The manipulation is a hand drag (0.30 m
// forward, 0.20 m down in 100 steps) and a torso bend (0 to 45 degrees forward in 100 steps).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "behavior/manipulations.hpp"
#include "behavior/posture_solver.hpp"
#include "scenarios.hpp"

namespace stance::bench {
namespace {

void BM_ManipulationStep(benchmark::State& state) {
  const Model& model = human();
  const auto method = static_cast<BalanceMethod>(state.range(0));
  const bool bend = state.range(1) != 0;
  const Data rest(model);
  Data data(model);
  PostureWorkspace ws(model);
  SolverOptions options = drag_options(SolverMethod::kLevenbergMarquardt);
  Constraint hand;
  hand.site = model.site_id("right_palm");
  const Vec3 start = site_pose(model, rest, hand.site).p;
  std::vector<double> micros, outer;
  micros.reserve(1 << 20);
  outer.reserve(1 << 20);
  long converged = 0, steps = 0;
  double worst_balance = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    data = rest;
    Behaviors b = behaviors_from_posture(model, data, ws.rig);
    b.balance.method = method;
    state.ResumeTiming();
    for (int step = 1; step <= 100; ++step) {
      const double t = step / 100.0;
      hand.target_position = start + Vec3(0.0, -0.20, 0.30) * t;
      if (bend) bend_torso(b, SpineBend{45.0 * M_PI / 180.0 * t, 0, 0}, b.distribution);
      const auto t0 = std::chrono::steady_clock::now();
      const PostureReport& r = solve_posture(
          model, data, b, bend ? std::span<const Constraint>() : std::span(&hand, 1), options, ws);
      const double us =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
      if (micros.size() < micros.capacity()) {
        micros.push_back(us);
        outer.push_back(r.balance_iterations);
      }
      ++steps;
      converged += r.solve.status == SolveStatus::kConverged ? 1 : 0;
      worst_balance = std::max(worst_balance, r.balance_error);
    }
  }
  state.counters["median_us"] = quantile(micros, 0.5);
  state.counters["p99_us"] = quantile(micros, 0.99);
  state.counters["median_outer_iterations"] = quantile(outer, 0.5);
  state.counters["max_outer_iterations"] = quantile(outer, 1.0);
  state.counters["converged_fraction"] =
      static_cast<double>(converged) / static_cast<double>(steps);
  state.counters["max_balance_error_mm"] = worst_balance * 1e3;
}
BENCHMARK(BM_ManipulationStep)
    ->ArgsProduct({{static_cast<int>(BalanceMethod::kExact),
                    static_cast<int>(BalanceMethod::kFixedPoint)},
                   {0, 1}})
    ->ArgNames({"balance", "bend"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace stance::bench

BENCHMARK_MAIN();
