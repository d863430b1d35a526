// Issue #4: playing a 10 s timeline of 20 overlapping actions (reaches of both hands, torso bends,
// pelvis twists, centre-of-mass shifts, heel raises, a head aim) at 60 Hz on the default figure:
// the cost of each frame (one posture solve from the previous frame, checkpoints included), and
// the cost of seeking to a random time — with the checkpoints of one playthrough in place (warm),
// and right after an edit at t = 0 that dropped them all (cold: a replay from zero).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>

#include <time.h>

#include "scenarios.hpp"
#include "timeline/playback.hpp"
#include "timeline/timeline.hpp"

namespace stance::bench {
namespace {

constexpr double kDuration = 10.0;

Action reach(const char* site, double start, double end, const Vec3& target) {
  Action a;
  a.kind = ActionKind::kReach;
  a.site = site;
  a.start = start;
  a.end = end;
  a.target.position = target;
  a.profile.kind = ProfileKind::kEaseInOut;
  return a;
}

// The 20 actions; at any time 7 to 11 of them are active.
Timeline twenty_actions(const Model& model, const Data& rest, const Behaviors& b) {
  Timeline tl;
  const Vec3 right = site_pose(model, rest, model.site_id("right_palm")).p;
  const Vec3 left = site_pose(model, rest, model.site_id("left_palm")).p;
  const double r_times[4][2] = {{0, 3}, {2, 5.5}, {5, 8}, {7.5, 10}};
  const double l_times[4][2] = {{0.5, 3.5}, {3, 6.5}, {6, 9}, {8.5, 10}};
  const Vec3 offsets[4] = {
      {0.05, 0.30, 0.30}, {-0.10, 0.40, 0.20}, {0.10, 0.20, 0.35}, {0.0, 0.10, 0.10}};
  for (int i = 0; i < 4; ++i) {
    add_action(tl, model, reach("right_palm", r_times[i][0], r_times[i][1], right + offsets[i]));
    const Vec3 mirrored(-offsets[3 - i].x(), offsets[3 - i].y(), offsets[3 - i].z());
    add_action(tl, model, reach("left_palm", l_times[i][0], l_times[i][1], left + mirrored));
  }
  const double bends[3][2] = {{0, 4}, {3.5, 7}, {6.5, 10}};
  for (int i = 0; i < 3; ++i) {
    Action a;
    a.kind = ActionKind::kBendTorso;
    a.start = bends[i][0];
    a.end = bends[i][1];
    a.target.bend = SpineBend{0.30 - 0.12 * i, 0.08 * (i - 1), 0.10 * (1 - i)};
    a.weight.kind = WeightKind::kEaseInOut;
    add_action(tl, model, a);
  }
  const double twists[3][2] = {{1, 4.5}, {4, 7.5}, {7, 10}};
  for (int i = 0; i < 3; ++i) {
    Action a;
    a.kind = ActionKind::kRotatePelvis;
    a.start = twists[i][0];
    a.end = twists[i][1];
    a.target.orientation = Quat(Eigen::AngleAxisd(0.15 * (1 - i), Vec3::UnitY()) *
                                Eigen::AngleAxisd(0.05 * i, Vec3::UnitX()) * b.pelvis_orientation)
                               .normalized();
    add_action(tl, model, a);
  }
  const double coms[2][2] = {{0, 5}, {4.5, 10}};
  for (int i = 0; i < 2; ++i) {
    Action a;
    a.kind = ActionKind::kMoveCom;
    a.start = coms[i][0];
    a.end = coms[i][1];
    a.target.position = b.balance.point + Vec3(i == 0 ? 0.03 : -0.02, 0.0, 0.01);
    a.profile.kind = ProfileKind::kEaseInOut;
    add_action(tl, model, a);
  }
  const double heels[2][2] = {{2, 5}, {6, 9}};
  for (int i = 0; i < 2; ++i) {
    Action a;
    a.kind = ActionKind::kRaiseHeel;
    a.foot = Foot::kRight;
    a.start = heels[i][0];
    a.end = heels[i][1];
    a.target.angle = i == 0 ? 0.25 : 0.0;
    add_action(tl, model, a);
  }
  const double aims[2][2] = {{0, 6}, {5.5, 10}};
  for (int i = 0; i < 2; ++i) {
    Action a;
    a.kind = ActionKind::kConstraint;
    a.site = "eyes_midpoint";
    a.goal.kind = ConstraintKind::kAim;
    a.goal.site_axis = Vec3::UnitZ();
    a.start = aims[i][0];
    a.end = aims[i][1];
    a.target.position = Vec3(i == 0 ? 0.6 : -0.5, 1.4, 2.5);
    add_action(tl, model, a);
  }
  return tl;
}

struct Fixture {
  Fixture()
      : model(human()),
        rest(model),
        rig(make_behavior_rig(model)),
        base(behaviors_from_posture(model, rest, rig)),
        timeline(twenty_actions(model, rest, base)) {}
  const Model& model;
  Data rest;
  BehaviorRig rig;
  Behaviors base;
  Timeline timeline;
};

double micros_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

// This thread's CPU time, us: unlike wall time, not inflated when a loaded machine preempts us.
double thread_cpu_micros() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

void BM_TimelinePlayFrame(benchmark::State& state) {
  const Fixture fx;
  Playback pb(fx.model, fx.rest, fx.base);
  const int frames = frame_at(fx.timeline.settings, kDuration);
  std::vector<double> micros, cpu;
  micros.reserve(1 << 18);
  cpu.reserve(1 << 18);
  long converged = 0, solved = 0, restarted = 0;
  double worst_balance = 0.0;
  std::size_t most_active = 0;
  for (auto _ : state) {
    state.PauseTiming();
    invalidate(pb);  // every playthrough from t = 0
    state.ResumeTiming();
    for (int k = 0; k <= frames; ++k) {
      const double c0 = thread_cpu_micros();
      const auto t0 = std::chrono::steady_clock::now();
      const TimelineFrame& f = evaluate_frame(pb, fx.timeline, k);
      const double us = micros_since(t0);
      if (micros.size() < micros.capacity()) {
        micros.push_back(us);
        cpu.push_back(thread_cpu_micros() - c0);
      }
      ++solved;
      converged += f.report.solve.status == SolveStatus::kConverged ? 1 : 0;
      restarted += f.report.restarted ? 1 : 0;
      worst_balance = std::max(worst_balance, f.report.balance_error);
      most_active = std::max(most_active, f.active.size());
    }
  }
  state.counters["actions"] = static_cast<double>(fx.timeline.actions.size());
  state.counters["max_active"] = static_cast<double>(most_active);
  state.counters["median_us"] = quantile(micros, 0.5);
  state.counters["p99_us"] = quantile(micros, 0.99);
  state.counters["max_us"] = quantile(micros, 1.0);
  state.counters["median_cpu_us"] = quantile(cpu, 0.5);
  state.counters["p99_cpu_us"] = quantile(cpu, 0.99);
  state.counters["max_cpu_us"] = quantile(cpu, 1.0);
  state.counters["converged_fraction"] =
      static_cast<double>(converged) / static_cast<double>(solved);
  state.counters["max_balance_error_mm"] = worst_balance * 1e3;
  state.counters["restarted_fraction"] =
      static_cast<double>(restarted) / static_cast<double>(solved);
}
BENCHMARK(BM_TimelinePlayFrame)->Unit(benchmark::kMillisecond);

// cold = 0: seeks with the checkpoints of a playthrough in place; 1: each seek right after an
// edit at t = 0 (a replay from zero, the worst case).
void BM_TimelineSeek(benchmark::State& state) {
  const bool cold = state.range(0) != 0;
  const Fixture fx;
  Playback pb(fx.model, fx.rest, fx.base);
  evaluate(pb, fx.timeline, kDuration);  // one playthrough builds the checkpoints
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> when(0.0, kDuration);
  std::vector<double> micros, cpu;
  micros.reserve(1 << 16);
  cpu.reserve(1 << 16);
  for (auto _ : state) {
    const double t = when(rng);
    state.PauseTiming();
    if (cold) invalidate(pb);
    state.ResumeTiming();
    const double c0 = thread_cpu_micros();
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(evaluate(pb, fx.timeline, t).data.q.data());
    if (micros.size() < micros.capacity()) {
      micros.push_back(micros_since(t0));
      cpu.push_back(thread_cpu_micros() - c0);
    }
  }
  state.counters["checkpoint_interval"] = pb.options.checkpoint_interval;
  state.counters["median_ms"] = quantile(micros, 0.5) * 1e-3;
  state.counters["p99_ms"] = quantile(micros, 0.99) * 1e-3;
  state.counters["max_ms"] = quantile(micros, 1.0) * 1e-3;
  state.counters["median_cpu_ms"] = quantile(cpu, 0.5) * 1e-3;
  state.counters["p99_cpu_ms"] = quantile(cpu, 0.99) * 1e-3;
  state.counters["max_cpu_ms"] = quantile(cpu, 1.0) * 1e-3;
}
BENCHMARK(BM_TimelineSeek)->Arg(0)->Arg(1)->ArgNames({"cold"})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace stance::bench

BENCHMARK_MAIN();
