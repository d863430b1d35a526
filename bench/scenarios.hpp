#pragma once
/// The benchmark scenarios of issue #2, shared by the benchmark programs: the default figure
/// standing (left foot dominant, right foot ball + sole flat, centre of mass over the feet,
/// pelvis held) with the right hand dragged or reached.

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "behavior/standing.hpp"
#include "figure/human_figure.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "solver/solver.hpp"

namespace stance::bench {

inline std::atomic<long> g_allocations{0};

/// The default figure, built once.
inline const Model& human() {
  static const Model model = build_model(build_human_figure({}));
  return model;
}

/// Standing constraints plus a right-palm position goal (last), goal at the palm.
inline std::vector<Constraint> standing_with_hand(const Model& model, const Data& data) {
  std::vector<Constraint> cs = standing_constraints(model, data);
  Constraint hand;
  hand.kind = ConstraintKind::kPosition;
  hand.site = model.site_id("right_palm");
  hand.target_position = site_pose(model, data, hand.site).p;
  hand.name = "right_hand";
  cs.push_back(hand);
  return cs;
}

/// The p-quantile (0 = min, 0.5 = median, 1 = max) of a sample, by sorting a copy.
inline double quantile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

/// The accuracy the issue asks of every drag step: 1 mm and 0.5 degrees.
inline SolverOptions drag_options(SolverMethod method) {
  SolverOptions o;
  o.method = method;
  o.position_tolerance = 1e-3;
  o.angle_tolerance = 0.5 * M_PI / 180.0;
  return o;
}

}  // namespace stance::bench

// Count every heap allocation of the benchmark process.
__attribute__((noinline)) void* operator new(std::size_t size) {
  stance::bench::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// Out of line, so the compiler does not pair an inlined free() with a new-expression.
__attribute__((noinline)) void operator delete(void* p) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete(void* p, std::size_t) noexcept { std::free(p); }
